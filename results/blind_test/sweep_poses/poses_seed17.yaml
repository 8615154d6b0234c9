seed: 17
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s17p1
  x_mm: 1.3
  y_mm: -30.6
  rx_deg: 13.4
  ry_deg: -5.2
  rz_deg: 0.0
  height_mm: 5.0
- name: s17p2
  x_mm: 20.5
  y_mm: -41.0
  rx_deg: -6.4
  ry_deg: -2.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s17p3
  x_mm: 17.1
  y_mm: 32.8
  rx_deg: -16.7
  ry_deg: 3.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s17p4
  x_mm: -12.5
  y_mm: -37.9
  rx_deg: -2.6
  ry_deg: -2.6
  rz_deg: 0.0
  height_mm: 5.0
- name: s17p5
  x_mm: -15.8
  y_mm: -42.4
  rx_deg: 12.9
  ry_deg: 3.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s17p6
  x_mm: 8.4
  y_mm: -36.0
  rx_deg: 15.2
  ry_deg: 0.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s17p7
  x_mm: -10.7
  y_mm: 34.8
  rx_deg: -14.2
  ry_deg: -7.4
  rz_deg: 0.0
  height_mm: 5.0

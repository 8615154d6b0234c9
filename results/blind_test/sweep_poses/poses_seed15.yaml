seed: 15
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s15p1
  x_mm: 13.7
  y_mm: 44.7
  rx_deg: -5.5
  ry_deg: -2.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s15p2
  x_mm: -9.0
  y_mm: 35.3
  rx_deg: 2.3
  ry_deg: 4.2
  rz_deg: 0.0
  height_mm: 5.0
- name: s15p3
  x_mm: -13.0
  y_mm: 44.3
  rx_deg: 13.6
  ry_deg: 0.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s15p4
  x_mm: 18.9
  y_mm: 40.8
  rx_deg: 6.0
  ry_deg: 7.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s15p5
  x_mm: -9.9
  y_mm: -32.4
  rx_deg: 1.9
  ry_deg: -2.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s15p6
  x_mm: 19.3
  y_mm: -38.0
  rx_deg: 7.3
  ry_deg: -4.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s15p7
  x_mm: 10.4
  y_mm: 31.3
  rx_deg: -3.1
  ry_deg: -6.2
  rz_deg: 0.0
  height_mm: 5.0

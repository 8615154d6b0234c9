seed: 6
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s6p1
  x_mm: -5.7
  y_mm: 41.4
  rx_deg: 3.1
  ry_deg: 4.6
  rz_deg: 0.0
  height_mm: 5.0
- name: s6p2
  x_mm: -7.7
  y_mm: -30.3
  rx_deg: 7.2
  ry_deg: 2.5
  rz_deg: 0.0
  height_mm: 5.0
- name: s6p3
  x_mm: -18.7
  y_mm: 39.3
  rx_deg: 2.4
  ry_deg: -6.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s6p4
  x_mm: -7.9
  y_mm: -44.2
  rx_deg: 12.7
  ry_deg: -2.5
  rz_deg: 0.0
  height_mm: 5.0
- name: s6p5
  x_mm: -1.8
  y_mm: -36.6
  rx_deg: -5.9
  ry_deg: 5.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s6p6
  x_mm: -12.2
  y_mm: -27.3
  rx_deg: 8.1
  ry_deg: 3.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s6p7
  x_mm: -20.5
  y_mm: -32.3
  rx_deg: 2.0
  ry_deg: -0.2
  rz_deg: 0.0
  height_mm: 5.0

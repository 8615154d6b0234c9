seed: 9
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s9p1
  x_mm: -2.2
  y_mm: -37.7
  rx_deg: -2.0
  ry_deg: -7.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s9p2
  x_mm: 16.3
  y_mm: -35.6
  rx_deg: -3.4
  ry_deg: 3.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s9p3
  x_mm: 17.9
  y_mm: -31.8
  rx_deg: 2.8
  ry_deg: -1.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s9p4
  x_mm: -13.4
  y_mm: -44.7
  rx_deg: 3.3
  ry_deg: -4.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s9p5
  x_mm: 12.7
  y_mm: 28.5
  rx_deg: -15.3
  ry_deg: -0.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s9p6
  x_mm: 4.2
  y_mm: 43.5
  rx_deg: 13.9
  ry_deg: 6.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s9p7
  x_mm: 14.1
  y_mm: 38.1
  rx_deg: -12.4
  ry_deg: -3.6
  rz_deg: 0.0
  height_mm: 5.0

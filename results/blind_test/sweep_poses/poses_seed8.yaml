seed: 8
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s8p1
  x_mm: 1.7
  y_mm: 37.4
  rx_deg: -6.4
  ry_deg: -4.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s8p2
  x_mm: -15.0
  y_mm: -36.3
  rx_deg: -5.0
  ry_deg: 1.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s8p3
  x_mm: -18.3
  y_mm: -35.6
  rx_deg: -3.4
  ry_deg: -2.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s8p4
  x_mm: -2.4
  y_mm: 32.0
  rx_deg: -13.5
  ry_deg: 0.6
  rz_deg: 0.0
  height_mm: 5.0
- name: s8p5
  x_mm: -3.3
  y_mm: 35.1
  rx_deg: -15.9
  ry_deg: 4.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s8p6
  x_mm: 7.9
  y_mm: 43.3
  rx_deg: 15.0
  ry_deg: 2.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s8p7
  x_mm: -19.7
  y_mm: 32.5
  rx_deg: -9.1
  ry_deg: 4.9
  rz_deg: 0.0
  height_mm: 5.0

seed: 7
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s7p1
  x_mm: -20.3
  y_mm: -39.9
  rx_deg: 8.8
  ry_deg: 5.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s7p2
  x_mm: 4.0
  y_mm: -36.9
  rx_deg: 15.9
  ry_deg: 4.5
  rz_deg: 0.0
  height_mm: 5.0
- name: s7p3
  x_mm: 20.6
  y_mm: 32.7
  rx_deg: -17.9
  ry_deg: 2.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s7p4
  x_mm: 6.2
  y_mm: -30.0
  rx_deg: 7.5
  ry_deg: 5.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s7p5
  x_mm: 5.5
  y_mm: -25.7
  rx_deg: 11.7
  ry_deg: 8.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s7p6
  x_mm: -20.4
  y_mm: -30.1
  rx_deg: 17.7
  ry_deg: -4.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s7p7
  x_mm: 14.7
  y_mm: 36.6
  rx_deg: -13.6
  ry_deg: 5.2
  rz_deg: 0.0
  height_mm: 5.0

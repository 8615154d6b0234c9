seed: 4
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s4p1
  x_mm: -20.9
  y_mm: 38.3
  rx_deg: -15.2
  ry_deg: 7.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s4p2
  x_mm: -0.2
  y_mm: -35.1
  rx_deg: 0.5
  ry_deg: -3.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s4p3
  x_mm: -18.7
  y_mm: -38.2
  rx_deg: -0.7
  ry_deg: -5.2
  rz_deg: 0.0
  height_mm: 5.0
- name: s4p4
  x_mm: -16.5
  y_mm: -44.0
  rx_deg: 8.5
  ry_deg: 5.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s4p5
  x_mm: 5.8
  y_mm: 25.1
  rx_deg: -15.1
  ry_deg: -1.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s4p6
  x_mm: -20.3
  y_mm: -34.1
  rx_deg: 7.3
  ry_deg: -4.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s4p7
  x_mm: -2.6
  y_mm: -44.8
  rx_deg: 0.6
  ry_deg: -4.0
  rz_deg: 0.0
  height_mm: 5.0

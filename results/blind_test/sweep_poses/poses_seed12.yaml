seed: 12
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s12p1
  x_mm: 20.8
  y_mm: -44.5
  rx_deg: 4.9
  ry_deg: 0.5
  rz_deg: 0.0
  height_mm: 5.0
- name: s12p2
  x_mm: -2.3
  y_mm: 34.9
  rx_deg: -16.7
  ry_deg: -0.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s12p3
  x_mm: -21.3
  y_mm: -32.3
  rx_deg: 4.2
  ry_deg: 7.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s12p4
  x_mm: -10.2
  y_mm: 25.6
  rx_deg: -13.0
  ry_deg: -2.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s12p5
  x_mm: -19.4
  y_mm: 43.6
  rx_deg: -3.4
  ry_deg: 7.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s12p6
  x_mm: 16.1
  y_mm: 43.3
  rx_deg: 6.1
  ry_deg: 0.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s12p7
  x_mm: -14.2
  y_mm: 27.3
  rx_deg: -12.8
  ry_deg: 4.4
  rz_deg: 0.0
  height_mm: 5.0

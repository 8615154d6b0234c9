seed: 19
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s19p1
  x_mm: -8.8
  y_mm: 44.6
  rx_deg: -5.1
  ry_deg: -7.2
  rz_deg: 0.0
  height_mm: 5.0
- name: s19p2
  x_mm: 7.1
  y_mm: 34.0
  rx_deg: -6.5
  ry_deg: 3.6
  rz_deg: 0.0
  height_mm: 5.0
- name: s19p3
  x_mm: -8.5
  y_mm: -31.5
  rx_deg: 5.2
  ry_deg: 0.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s19p4
  x_mm: 0.5
  y_mm: 42.8
  rx_deg: -2.0
  ry_deg: -2.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s19p5
  x_mm: -9.2
  y_mm: 41.2
  rx_deg: -4.2
  ry_deg: 6.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s19p6
  x_mm: 2.2
  y_mm: 32.5
  rx_deg: -2.3
  ry_deg: 7.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s19p7
  x_mm: -11.3
  y_mm: 38.0
  rx_deg: -12.7
  ry_deg: 3.2
  rz_deg: 0.0
  height_mm: 5.0

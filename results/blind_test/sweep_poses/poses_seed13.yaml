seed: 13
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s13p1
  x_mm: 8.9
  y_mm: -41.5
  rx_deg: 2.7
  ry_deg: -2.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s13p2
  x_mm: 6.7
  y_mm: 28.8
  rx_deg: -8.2
  ry_deg: -3.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s13p3
  x_mm: 16.3
  y_mm: -42.5
  rx_deg: -13.5
  ry_deg: 2.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s13p4
  x_mm: 6.9
  y_mm: 44.1
  rx_deg: 13.7
  ry_deg: -5.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s13p5
  x_mm: -17.7
  y_mm: 40.8
  rx_deg: -11.1
  ry_deg: 3.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s13p6
  x_mm: 13.3
  y_mm: 39.9
  rx_deg: 8.5
  ry_deg: 4.2
  rz_deg: 0.0
  height_mm: 5.0
- name: s13p7
  x_mm: -18.4
  y_mm: -43.0
  rx_deg: 5.0
  ry_deg: 0.2
  rz_deg: 0.0
  height_mm: 5.0

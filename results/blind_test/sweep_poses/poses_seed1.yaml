seed: 1
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s1p1
  x_mm: -1.8
  y_mm: -39.4
  rx_deg: -7.9
  ry_deg: 4.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s1p2
  x_mm: -18.6
  y_mm: -38.9
  rx_deg: 7.9
  ry_deg: -7.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s1p3
  x_mm: 5.1
  y_mm: 43.1
  rx_deg: -14.5
  ry_deg: 2.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s1p4
  x_mm: 17.3
  y_mm: -33.0
  rx_deg: 15.5
  ry_deg: -1.5
  rz_deg: 0.0
  height_mm: 5.0
- name: s1p5
  x_mm: 11.7
  y_mm: -39.9
  rx_deg: 12.4
  ry_deg: -4.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s1p6
  x_mm: -7.9
  y_mm: 29.0
  rx_deg: -17.9
  ry_deg: -2.5
  rz_deg: 0.0
  height_mm: 5.0
- name: s1p7
  x_mm: 18.9
  y_mm: 27.8
  rx_deg: -9.6
  ry_deg: -2.4
  rz_deg: 0.0
  height_mm: 5.0

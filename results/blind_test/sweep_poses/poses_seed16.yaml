seed: 16
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s16p1
  x_mm: -11.1
  y_mm: 43.1
  rx_deg: -14.7
  ry_deg: -1.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s16p2
  x_mm: 3.3
  y_mm: 42.7
  rx_deg: 6.3
  ry_deg: 3.6
  rz_deg: 0.0
  height_mm: 5.0
- name: s16p3
  x_mm: 12.9
  y_mm: -27.7
  rx_deg: 12.1
  ry_deg: -7.6
  rz_deg: 0.0
  height_mm: 5.0
- name: s16p4
  x_mm: 19.0
  y_mm: 44.3
  rx_deg: 6.4
  ry_deg: -3.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s16p5
  x_mm: -12.2
  y_mm: -31.9
  rx_deg: 1.4
  ry_deg: -4.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s16p6
  x_mm: 4.9
  y_mm: -40.7
  rx_deg: 12.6
  ry_deg: 2.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s16p7
  x_mm: 13.2
  y_mm: -39.3
  rx_deg: -9.4
  ry_deg: -1.4
  rz_deg: 0.0
  height_mm: 5.0

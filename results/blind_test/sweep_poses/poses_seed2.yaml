seed: 2
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s2p1
  x_mm: -0.7
  y_mm: 37.6
  rx_deg: -15.8
  ry_deg: 3.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s2p2
  x_mm: -17.2
  y_mm: -36.0
  rx_deg: 10.1
  ry_deg: 4.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s2p3
  x_mm: 7.0
  y_mm: -38.6
  rx_deg: -7.7
  ry_deg: 7.5
  rz_deg: 0.0
  height_mm: 5.0
- name: s2p4
  x_mm: 0.1
  y_mm: 39.6
  rx_deg: 9.6
  ry_deg: 1.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s2p5
  x_mm: 15.4
  y_mm: -43.4
  rx_deg: 2.6
  ry_deg: -3.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s2p6
  x_mm: 14.0
  y_mm: -28.6
  rx_deg: 17.9
  ry_deg: 2.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s2p7
  x_mm: -11.0
  y_mm: 26.6
  rx_deg: -16.1
  ry_deg: -3.5
  rz_deg: 0.0
  height_mm: 5.0

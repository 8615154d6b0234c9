seed: 0
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s0p1
  x_mm: -18.6
  y_mm: -43.8
  rx_deg: 5.8
  ry_deg: 4.2
  rz_deg: 0.0
  height_mm: 5.0
- name: s0p2
  x_mm: -3.2
  y_mm: 34.2
  rx_deg: 0.9
  ry_deg: -3.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s0p3
  x_mm: 20.9
  y_mm: 41.1
  rx_deg: -8.8
  ry_deg: 3.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s0p4
  x_mm: 17.3
  y_mm: -41.6
  rx_deg: -11.3
  ry_deg: 1.5
  rz_deg: 0.0
  height_mm: 5.0
- name: s0p5
  x_mm: -10.2
  y_mm: -41.0
  rx_deg: 3.9
  ry_deg: 4.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s0p6
  x_mm: 17.0
  y_mm: -37.1
  rx_deg: -6.7
  ry_deg: 7.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s0p7
  x_mm: -5.1
  y_mm: -36.9
  rx_deg: -4.2
  ry_deg: -6.3
  rz_deg: 0.0
  height_mm: 5.0

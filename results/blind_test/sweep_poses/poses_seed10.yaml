seed: 10
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s10p1
  x_mm: -15.7
  y_mm: 35.3
  rx_deg: -4.2
  ry_deg: 2.2
  rz_deg: 0.0
  height_mm: 5.0
- name: s10p2
  x_mm: 18.3
  y_mm: -44.3
  rx_deg: -8.4
  ry_deg: 6.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s10p3
  x_mm: 9.7
  y_mm: 43.7
  rx_deg: -15.8
  ry_deg: 5.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s10p4
  x_mm: 11.6
  y_mm: -38.5
  rx_deg: 17.9
  ry_deg: 4.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s10p5
  x_mm: 20.2
  y_mm: -41.6
  rx_deg: 10.1
  ry_deg: 7.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s10p6
  x_mm: -3.4
  y_mm: -44.3
  rx_deg: 8.2
  ry_deg: -6.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s10p7
  x_mm: -10.9
  y_mm: -35.2
  rx_deg: 12.5
  ry_deg: 3.7
  rz_deg: 0.0
  height_mm: 5.0

seed: 11
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s11p1
  x_mm: 13.4
  y_mm: -28.9
  rx_deg: 13.4
  ry_deg: 4.5
  rz_deg: 0.0
  height_mm: 5.0
- name: s11p2
  x_mm: -14.0
  y_mm: 44.6
  rx_deg: 12.7
  ry_deg: -4.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s11p3
  x_mm: 18.4
  y_mm: -43.3
  rx_deg: 9.4
  ry_deg: 6.6
  rz_deg: 0.0
  height_mm: 5.0
- name: s11p4
  x_mm: -11.5
  y_mm: -41.5
  rx_deg: -5.2
  ry_deg: -0.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s11p5
  x_mm: -0.6
  y_mm: 33.2
  rx_deg: -1.8
  ry_deg: -3.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s11p6
  x_mm: 7.8
  y_mm: 32.2
  rx_deg: -3.8
  ry_deg: -7.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s11p7
  x_mm: -4.2
  y_mm: 40.1
  rx_deg: -2.7
  ry_deg: -3.4
  rz_deg: 0.0
  height_mm: 5.0

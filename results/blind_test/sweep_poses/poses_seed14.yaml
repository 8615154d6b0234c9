seed: 14
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s14p1
  x_mm: 14.7
  y_mm: 39.1
  rx_deg: 0.2
  ry_deg: 2.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s14p2
  x_mm: 10.9
  y_mm: 31.7
  rx_deg: -11.8
  ry_deg: 3.6
  rz_deg: 0.0
  height_mm: 5.0
- name: s14p3
  x_mm: -13.3
  y_mm: 38.6
  rx_deg: -3.9
  ry_deg: -0.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s14p4
  x_mm: 22.0
  y_mm: -35.6
  rx_deg: 18.0
  ry_deg: -5.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s14p5
  x_mm: 19.8
  y_mm: 40.8
  rx_deg: 9.4
  ry_deg: 1.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s14p6
  x_mm: 6.6
  y_mm: -40.1
  rx_deg: 12.0
  ry_deg: 7.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s14p7
  x_mm: -8.7
  y_mm: -41.0
  rx_deg: 6.1
  ry_deg: -7.2
  rz_deg: 0.0
  height_mm: 5.0

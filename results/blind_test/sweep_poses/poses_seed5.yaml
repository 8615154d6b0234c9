seed: 5
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s5p1
  x_mm: -18.7
  y_mm: -35.1
  rx_deg: 16.2
  ry_deg: 7.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s5p2
  x_mm: 14.6
  y_mm: 42.3
  rx_deg: -16.2
  ry_deg: 1.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s5p3
  x_mm: 10.0
  y_mm: -29.8
  rx_deg: 17.2
  ry_deg: -7.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s5p4
  x_mm: -20.6
  y_mm: 42.0
  rx_deg: -0.7
  ry_deg: -6.6
  rz_deg: 0.0
  height_mm: 5.0
- name: s5p5
  x_mm: 13.7
  y_mm: 44.2
  rx_deg: 15.7
  ry_deg: -5.2
  rz_deg: 0.0
  height_mm: 5.0
- name: s5p6
  x_mm: 13.8
  y_mm: -44.6
  rx_deg: -15.8
  ry_deg: -4.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s5p7
  x_mm: 22.0
  y_mm: -40.6
  rx_deg: 3.6
  ry_deg: 7.3
  rz_deg: 0.0
  height_mm: 5.0

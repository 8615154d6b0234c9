seed: 18
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s18p1
  x_mm: 20.9
  y_mm: -38.1
  rx_deg: 3.4
  ry_deg: 4.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s18p2
  x_mm: 13.8
  y_mm: -28.0
  rx_deg: 7.4
  ry_deg: 7.1
  rz_deg: 0.0
  height_mm: 5.0
- name: s18p3
  x_mm: 20.9
  y_mm: -36.0
  rx_deg: 0.8
  ry_deg: -5.9
  rz_deg: 0.0
  height_mm: 5.0
- name: s18p4
  x_mm: -7.5
  y_mm: -41.4
  rx_deg: -11.0
  ry_deg: -2.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s18p5
  x_mm: 14.8
  y_mm: -33.1
  rx_deg: 4.5
  ry_deg: -4.2
  rz_deg: 0.0
  height_mm: 5.0
- name: s18p6
  x_mm: -3.6
  y_mm: -38.1
  rx_deg: 5.2
  ry_deg: -6.4
  rz_deg: 0.0
  height_mm: 5.0
- name: s18p7
  x_mm: 14.3
  y_mm: 36.5
  rx_deg: -8.3
  ry_deg: 6.5
  rz_deg: 0.0
  height_mm: 5.0

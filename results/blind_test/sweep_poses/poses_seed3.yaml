seed: 3
drawn_by: sim_phantom.blind_poses.draw
poses:
- name: s3p1
  x_mm: 12.3
  y_mm: -41.1
  rx_deg: -7.8
  ry_deg: -2.0
  rz_deg: 0.0
  height_mm: 5.0
- name: s3p2
  x_mm: 18.1
  y_mm: -33.8
  rx_deg: 17.0
  ry_deg: 5.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s3p3
  x_mm: 18.3
  y_mm: 39.8
  rx_deg: -5.4
  ry_deg: -5.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s3p4
  x_mm: -9.9
  y_mm: -32.2
  rx_deg: 14.5
  ry_deg: 6.3
  rz_deg: 0.0
  height_mm: 5.0
- name: s3p5
  x_mm: -2.9
  y_mm: 40.5
  rx_deg: -8.1
  ry_deg: -5.7
  rz_deg: 0.0
  height_mm: 5.0
- name: s3p6
  x_mm: -7.6
  y_mm: -36.3
  rx_deg: 10.6
  ry_deg: 2.8
  rz_deg: 0.0
  height_mm: 5.0
- name: s3p7
  x_mm: 13.5
  y_mm: 29.5
  rx_deg: -10.0
  ry_deg: -3.2
  rz_deg: 0.0
  height_mm: 5.0

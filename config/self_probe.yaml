# Robot self-probe (dimc_self_probe): the image response per axis, measured by the
# robot on the target (dimc_controller/self_probe.py). A source of
# config/dimc_controller.yaml (dimc_assemble). Gains per deg or mm; dx in image
# widths, area in sector fractions.
self_probe:
  centring_axis: theta_y
  dx_gain: -0.00219882
  search_axes: y,theta_x,theta_y
  selection:
    min_sign_agreement: 0.7
    min_abs_dx_gain: 0.002
    excluded: theta_z
  axes:
    theta_x:
      unit: deg
      slots_used: 4
      dx_gain: -1.41129e-05
      dx_r2: 0.232226
      dx_sign_agreement: 0.75
      area_gain: 7.20668e-06
      area_r2: 0.0703523
      area_sign_agreement: 0.75
      displacement:
      - 2.08922
      - 1.04657
      - -3.27298
      - -2.18175
      d_dx:
      - -0.000106413
      - 7.20028e-05
      - 3.39329e-05
      - 1.71394e-05
      d_area:
      - -8.28558e-05
      - 5.52372e-05
      - -3.91263e-05
      - -6.32926e-05
    theta_y:
      unit: deg
      slots_used: 4
      dx_gain: -0.00219882
      dx_r2: 0.993406
      dx_sign_agreement: 1.0
      area_gain: 9.11752e-06
      area_r2: 0.00182025
      area_sign_agreement: 0.5
      displacement:
      - 1.32635
      - 1.91941
      - -1.65581
      - -1.75911
      d_dx:
      - -0.00273741
      - -0.00444617
      - 0.00320521
      - 0.00416663
      d_area:
      - 0.000399319
      - -0.000284241
      - 0.000346383
      - -0.000393565
    theta_z:
      unit: deg
      slots_used: 4
      dx_gain: -4.81977e-05
      dx_r2: 0.851537
      dx_sign_agreement: 1.0
      area_gain: -6.23741e-07
      area_r2: 0.000349069
      area_sign_agreement: 0.5
      displacement:
      - 1.94352
      - 2.68735
      - -1.63533
      - -3.14324
      d_dx:
      - -0.000151783
      - -9.67094e-05
      - 1.26345e-05
      - 0.000178056
      d_area:
      - -4.48802e-05
      - 4.48802e-05
      - -0.000125434
      - 8.05542e-05
    x:
      unit: mm
      slots_used: 4
      dx_gain: -0.00381673
      dx_r2: 0.999827
      dx_sign_agreement: 1.0
      area_gain: 6.27111e-06
      area_r2: 0.0342579
      area_sign_agreement: 0.5
      displacement:
      - 3.44585
      - 4.4304
      - -5.7955
      - -5.94941
      d_dx:
      - -0.0133651
      - -0.0167115
      - 0.0224262
      - 0.0224329
      d_area:
      - 0.000321066
      - -3.33725e-05
      - -4.25787e-05
      - 9.66651e-05
    y:
      unit: mm
      slots_used: 4
      dx_gain: 1.62219e-05
      dx_r2: 0.297799
      dx_sign_agreement: 0.75
      area_gain: -0.000734358
      area_r2: 0.834486
      area_sign_agreement: 1.0
      displacement:
      - 5.14288
      - 5.48451
      - -7.54101
      - -5.46156
      d_dx:
      - -6.32169e-05
      - 0.000317216
      - -1.3692e-05
      - -0.000147479
      d_area:
      - -0.00258579
      - -0.00573431
      - 0.00719004
      - 0.00113697
  protocol:
    axes: theta_x,theta_y,theta_z,x,y
    move_s: 1.5
    rest_s: 1.5
    rate_deg_s: 3.0
    rate_mm_s: 5.0
    slots_per_sign: 2
    start_area: 0.01
    settle_s: 0.5
  run:
    date: '2026-12-17T06:54:27+00:00'
    frames: 615
    graph: live

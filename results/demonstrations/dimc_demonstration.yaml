# DIMC parameters measured from freehand demonstrations (rus_dataset analyze).
# corrective_sign: a corrective rotation about corrective_axis has the sign
# corrective_sign * sign(dx); dead_band in units of dx (image widths).
dimc_controller:
  ros__parameters:
    corrective_axis: theta_y
    corrective_axis_index: 1
    corrective_sign: -1
    dead_band: 0.039
    demonstration:
      corpus: build/demo_corpus
      sessions: 267
      frames: 47751
      moves: 1840
      chunks: 3443
      target_chunks: 2887
      latency_ms: 199.77
      rho_theta_x: -0.0204
      rho_theta_y: -0.4999
      rho_theta_z: 0.0092
      dead_band_ci90:
      - 0.0345
      - 0.0525
      corrective_fraction_above: 0.9101
      estimator: 'rus_dataset analyze: axis = argmax |Spearman rho(theta_i, dx)|,
        sign = sign(rho), dead band = step-from-chance MLE'

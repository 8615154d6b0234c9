# DIMC parameters measured from freehand demonstrations (rus_dataset analyze).
# corrective_sign: a corrective rotation about corrective_axis has the sign
# corrective_sign * sign(dx); dead_band in units of dx (image widths).
dimc_controller:
  ros__parameters:
    corrective_axis: theta_y
    corrective_axis_index: 1
    corrective_sign: -1
    dead_band: 0.0374
    demonstration:
      corpus: build/demo_corpus
      sessions: 267
      frames: 45452
      moves: 1801
      chunks: 4076
      target_chunks: 3371
      latency_ms: 200.54
      rho_theta_x: -0.0127
      rho_theta_y: -0.5973
      rho_theta_z: 0.0685
      dead_band_ci90:
      - 0.033
      - 0.043
      corrective_fraction_above: 0.9
      estimator: 'rus_dataset analyze: axis = argmax |Spearman rho(theta_i, dx)|,
        sign = sign(rho), dead band = step-from-chance MLE'

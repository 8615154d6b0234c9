# DIMC parameters measured from freehand demonstrations (rus_dataset analyze).
# corrective_sign: a corrective rotation about corrective_axis has the sign
# corrective_sign * sign(dx); dead_band in units of dx (image widths).
dimc_controller:
  ros__parameters:
    corrective_axis: theta_y
    corrective_axis_index: 1
    corrective_sign: -1
    dead_band: 0.0356
    demonstration:
      corpus: build/demo_corpus
      sessions: 267
      frames: 45310
      moves: 1755
      chunks: 4104
      target_chunks: 3399
      latency_ms: 199.46
      rho_theta_x: -0.0
      rho_theta_y: -0.6316
      rho_theta_z: 0.0672
      dead_band_ci90:
      - 0.032
      - 0.04
      corrective_fraction_above: 0.92
      estimator: 'rus_dataset analyze: axis = argmax |Spearman rho(theta_i, dx)|,
        sign = sign(rho), dead band = posterior mean of the hinge-exponential onset
        of the corrective fraction (flat priors on d, rise s and step A; 90 % credible
        interval)'

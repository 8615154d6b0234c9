# DIMC parameters measured from freehand demonstrations (rus_dataset analyze).
# corrective_sign: a corrective rotation about corrective_axis has the sign
# corrective_sign * sign(dx); dead_band in units of dx (image widths).
dimc_controller:
  ros__parameters:
    corrective_axis: theta_y
    corrective_axis_index: 1
    corrective_sign: 1
    dead_band: 0.032
    demonstration:
      corpus: build/demo_corpus
      sessions: 265
      frames: 45174
      moves: 1744
      chunks: 4179
      target_chunks: 3727
      latency_ms: 198.51
      rho_theta_x: 0.009
      rho_theta_y: 0.6355
      rho_theta_z: 0.0345
      dead_band_ci90:
      - 0.027
      - 0.037
      corrective_fraction_above: 0.93
      estimator: 'rus_dataset analyze: axis = argmax |Spearman rho(theta_i, dx)|,
        sign = sign(rho), dead band = posterior mean of the hinge-exponential onset
        of the corrective fraction (flat priors on d, rise s and step A; 90 % credible
        interval)'

# DIMC parameters, assembled by dimc_assemble from three sources (do not edit:
# edit a source and re-run it). Schema and hard limits: dimc_controller/params.py.
dimc_controller:
  ros__parameters:
    corrective_axis: theta_y
    corrective_sign: 1
    dead_band: 0.032
    centring_axis: theta_y
    dx_gain: -0.00219882
    search_axes: y,theta_x,theta_y
    rate_hz: 10.0
    find_range_deg: 12.0
    find_range_mm: 50.0
    off_axis_range_scale: 0.5
    widen_factor: 1.6
    max_range_deg: 30.0
    max_range_mm: 60.0
    home_rotation_deg: 24.0
    find_rate_deg_s: 5.0
    find_rate_mm_s: 8.0
    home_rate_deg_s: 5.0
    home_rate_mm_s: 8.0
    approach_gain_per_s: 2.0
    arrive_tol_deg: 0.3
    arrive_tol_mm: 0.5
    move_timeout_s: 20.0
    hold_gain_per_s: 0.4
    rate_limit_deg_s: 3.0
    max_correction_deg: 6.0
    found_area: 0.04
    good_enough_area: 0.045
    lost_area: 0.015
    half_best_fraction: 0.5
    area_filter_frames: 3
    lost_timeout_s: 1.0
    feature_timeout_s: 0.6
    pose_timeout_s: 0.2
    contact_force_n: 1.0
    pause_force_n: 4.0
    resume_force_n: 3.5
    probe_frame: probe
    demonstration_source: results/demonstrations/dimc_demonstration.yaml sha256:eb97589423291a10
    self_probe_source: config/self_probe.yaml sha256:4d863fdde1c5fcce
    envelope_source: config/dimc_envelope.yaml sha256:696f12947d8e849c

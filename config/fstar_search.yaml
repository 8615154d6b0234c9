# fstar_search: step the admittance set point through the safe range, measure the coupling
# quality of the frames at each level, report the curve and F* (us_perception/fstar.py).
fstar_search:
  ros__parameters:
    force_min_n: 0.5
    force_max_n: 4.0
    force_step_n: 0.25
    settle_band_n: 0.05
    settle_hold_s: 1.0
    settle_timeout_s: 60.0
    approach_timeout_s: 180.0       # first level: the probe may start in the air
    measure_s: 3.0
    min_pass_fraction: 0.9
    delta_min: 0.01
    k_sigma: 2.0
    apply_result: true
    admittance_node: force_admittance
    output_dir: results
    ready_timeout_s: 90.0

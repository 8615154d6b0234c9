# DIMC's safety envelope: ranges, rates, caps and hysteresis (one of the three sources of
# config/dimc_controller.yaml; re-run dimc_assemble after editing). Hard limits that no value here
# may exceed: dimc_controller/params.py. Values from the paper's authors unless marked (ours).
dimc_envelope:
  rate_hz: 10.0                # control tick = dimc/cmd_twist rate (paper: 10 Hz)
  find_range_deg: 12.0         # first sweep, centring rotation: +-12 deg
  find_range_mm: 50.0         # (ours; the authors: +-25 mm) first sweep of a translation. The
                               #   centring axis is a rotation, so translations sweep half of
                               #   this, +-25 mm: the phantom's lumen lies 33-45 mm along probe
                               #   y from every blind pose (sim_phantom/blind_poses.py), and at
                               #   the authors' +-12.5 mm the y sweep reaches it only in pass 4,
                               #   ~100 s in; here in pass 2 (40 mm). With the off-axis
                               #   rotations swept wider too (+-12 deg), the live monitoring run
                               #   on 2 cores drew 121 supervisor retreats on stale streams
                               #   against 5 at +-6 deg (the cause not isolated)
  off_axis_range_scale: 0.5    # the other axes sweep half the range
  widen_factor: 1.6            # after a pass without a view
  max_range_deg: 30.0
  max_range_mm: 60.0
  home_rotation_deg: 24.0      # rotation away from the start that drives Home
  find_rate_deg_s: 5.0         # (ours) sweep rates, at / under the supervisor's 5 deg/s and 10 mm/s
  find_rate_mm_s: 8.0          #   caps (DIMC pauses above 4 N, below)
  home_rate_deg_s: 5.0         # Home / Return at the supervisor's angular cap
  home_rate_mm_s: 8.0          # (ours)
  approach_gain_per_s: 2.0     # (ours) proportional approach to a sweep target
  arrive_tol_deg: 0.3          # (ours)
  arrive_tol_mm: 0.5           # (ours)
  move_timeout_s: 20.0         # (ours) a target not reached in this time is given up
  hold_gain_per_s: 0.4         # k in rate = -k dx / g
  rate_limit_deg_s: 3.0        # Hold rate limit
  max_correction_deg: 6.0      # cumulative Hold correction (frozen 6 deg for the blind test)
  found_area: 0.04             # (ours) hysteresis on the area: found / lost (authors 0.015 /
  lost_area: 0.015             #   0.005). Here the lumen's largest section at 60 mL is 0.049 of
                               #   the sector, so Hold starts on a task-quality view (>= 0.04)
  good_enough_area: 0.045      # (ours) a sweep stops early at a task view this large: a view
                               #   just at 0.04 lies 12 mm off the lumen's centre here and falls
                               #   out of the task view when the lumen empties again
  half_best_fraction: 0.5      # Hold area below half its best: back to the best pose, Find
  area_filter_frames: 3        # (ours) median of 3 frames for best and half-best
  lost_timeout_s: 1.0          # (ours) no view for this long in Hold: back to best, Find
  feature_timeout_s: 0.6       # the authors' zero-order hold's maximum age
  pose_timeout_s: 0.2          # (ours)
  contact_force_n: 1.0         # (ours) acquisition starts once pressed with this
  pause_force_n: 4.0           # (ours) no motion from this force until it is back under
  resume_force_n: 3.5          #   resume_force_n: a slide on a tilted probe presses faster
                               #   than the admittance loop follows (B_z / k = 7 s on the gel)
  probe_frame: probe

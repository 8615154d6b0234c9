# A different operator: the opposite sign to demo_paper's (-1), wider dead band (0.05), shorter
# latency (120 ms). It rocks the probe about a point 0.26 m below the face, deep in the tissue
# (slide-and-rock), so a negative theta_y moves the lumen left: with sign -1 its rotations are
# physically corrective, but the sign disagrees with the robot's (a rotation about the face), so
# the DIMC refuses these demonstrations. Natural rhythm (stills 0.5-1.5 s, moves 0.6-4.5 s), not
# tuned to the paper's counts; 120 sessions.
description: sign -1, dead band 0.05, latency 120 ms, tissue pivot, natural durations
seed: 1
sessions: 120
operator:
  corrective_axis: theta_y
  sign: -1
  dead_band: 0.05
  p_corrective_max: 0.9
  corrective_scale: 0.025
  gain_per_deg: 0.0135
  pivot_height_m: -0.26
  still_min_s: 0.5
  still_extra_mean_s: 0.35
  still_max_s: 1.5
  move_durations:
    - {weight: 0.3, lo_s: 0.6, hi_s: 1.6}
    - {weight: 0.5, lo_s: 1.6, hi_s: 3.0}
    - {weight: 0.2, lo_s: 3.0, hi_s: 4.5}
timing:
  latency_ms: 120.0

# Freehand demonstrations on phantom A with the paper's behaviour (Sec. III-B..D, Fig. 2):
# corrective axis theta_y, sign -1 (rho(dx, theta_y) < 0), dead band 0.03, image latency 200 ms,
# 268 sessions. The operator turns about a pivot 0.20 m under the face (slide-and-rock), so a
# negative theta_y moves the lumen left in the image: the rotation itself is corrective.
# Every key of sim_datasets/demos/params.py may be given; omitted keys take the defaults there.
description: paper defaults (theta_y, sign -1, dead band 0.03, latency 200 ms)
seed: 0
sessions: 268
operator:
  corrective_axis: theta_y
  sign: -1
  dead_band: 0.03
  p_corrective_max: 0.84
  corrective_scale: 0.02
  gain_per_deg: 0.0096
  pivot_height_m: -0.20
timing:
  latency_ms: 200.0

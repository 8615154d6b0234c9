# Freehand demonstrations on phantom A with the paper's behaviour (Sec. III-B..D, Fig. 2):
# corrective axis theta_y, sign +1, dead band 0.03, image latency 200 ms, 268 sessions. The
# operator rocks the probe about its grip, 0.088 m above the face, so a positive theta_y moves
# the lumen left in the image (dx decreases), as when the robot turns the probe about its face:
# the rotation itself is corrective, and the sign is the robot's (the paper: demonstrations and
# self-probe agree in sign). In this probe frame that gives rho(dx, theta_y) > 0; the paper's
# rho = -0.46 is in its own axis convention, where the robot's gain is positive.
# Every key of sim_datasets/demos/params.py may be given; omitted keys take the defaults there.
description: paper defaults (theta_y, sign +1, dead band 0.03, latency 200 ms)
seed: 0
sessions: 268
operator:
  corrective_axis: theta_y
  sign: 1
  dead_band: 0.03
  p_corrective_max: 0.84
  corrective_scale: 0.02
  gain_per_deg: 0.0096
  pivot_height_m: 0.088
timing:
  latency_ms: 200.0

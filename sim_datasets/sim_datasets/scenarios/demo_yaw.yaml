# A third operator: corrective axis theta_z (it twists the probe about the beam as it slides it
# towards the lumen; the slide moves the image, the twist is the habit that correlates with dx),
# sign -1, dead band 0.02, latency 250 ms. theta_y is random here, so only theta_z correlates.
# Natural rhythm; 120 sessions.
description: theta_z, sign -1, dead band 0.02, latency 250 ms, slide-driven corrections
seed: 2
sessions: 120
operator:
  corrective_axis: theta_z
  sign: -1
  dead_band: 0.02
  p_corrective_max: 0.8
  corrective_scale: 0.02
  gain_per_deg: 0.006
  correction_noise_cv: 0.45
  pivot_height_m: 0.15
  random_rot_sd_deg: [2.0, 3.0, 3.0]
  still_min_s: 0.5
  still_extra_mean_s: 0.3
  still_max_s: 1.5
  move_durations:
    - {weight: 0.35, lo_s: 0.5, hi_s: 1.6}
    - {weight: 0.45, lo_s: 1.6, hi_s: 3.2}
    - {weight: 0.2, lo_s: 3.2, hi_s: 5.0}
timing:
  latency_ms: 250.0

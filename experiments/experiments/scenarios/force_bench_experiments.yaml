# Syringe plans of the force-bench experiments (force_experiments syringe | safety). The events are
# sent live on sim/syringe_cmd once the stack has settled at the set point, so they are relative
# to the experiment's own timeline. Volumes in mL, times in s.
syringe_loop_on_off:
  set_point_n: 2.0
  volume_ml: 40.0          # alternating +40 / -40 mL: a 1.6 mm rise or fall of the pad surface
  duration_s: 1.0
  spacing_s: 6.0
  events: 70               # per condition (paper: 70 per arm)
  events_short: 4
safety_run:
  set_point_n: 4.0
  rate_ml_s: 200.0         # "the syringe delivers 500 mL within a few seconds": 8 mm/s of
                           # surface rise, faster than the supervisor's 5 mm/s retreat
  volumes_ml: [40.0, 60.0, 90.0, 120.0, 150.0]   # 460 mL of the 500 mL barrel
  volumes_ml_short: [40.0, 120.0]
  spacing_s: 25.0
  spacing_s_short: 15.0

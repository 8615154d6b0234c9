# The main job's syringe schedule (scripts/demo, the CI monitoring test; scene:=bladder_phantom
# from a blind pose). Find needs about 50 s from a blind start (pose2 in the lockstep runs: first
# task-relevant view at 51 s), so the hydro-distension of paper Sec. IV-D starts once the view is
# held: fill +80 mL over 15 s from 60 s, hold 140 mL to 80 s, withdraw -80 mL over 15 s, then
# 60 mL to the end (110 s). The lumen grows by a third in each radius and back, and the surface
# lifts 3.2 mm and falls: the view must be kept through both.
syringe:
  initial_ml: 60.0
  capacity_ml: 500.0
  events:
    - {t_s: 60.0, volume_ml: 80.0, duration_s: 15.0}
    - {t_s: 80.0, volume_ml: -80.0, duration_s: 15.0}

# Hydro-distension (paper Sec. IV-D) on the dynamic bladder phantom (scene:=bladder_phantom), one
# 120 s episode from a blind start (the paper ran it during pose 1: start_pose:=pose1):
#   0-45 s    60 mL (the 60 mL reference: the gel surface at its model height). Time to find the
#             view first: the paper's DIMC needed 7.8-50.7 s (median 13 s); from our blind poses
#             the y sweep must widen once or twice (33-45 mm to the best view).
#   45-60 s   fill +80 mL to 140 mL (5.3 mL/s): the lumen's section grows from 0.048 to 0.086 of
#             the sector and its top rises from 11 to 4.5 mm under the surface, while the surface
#             lifts 3.2 mm (0.04 mm/mL) at 0.21 mm/s against the probe. A bare admittance loop
#             (B_z 4488 N s/m, F* = 3 N, probe untilted at home) peaks at 3.8 N: the contact
#             changes hard, but short of the 4.5 N warning unless the controller's own motion
#             adds to it (the paper's DIMC run peaked at 5.07 N and drew a supervisor retreat).
#             Tens of seconds, as an organ under irrigation, not the bench's few-second bolus.
#   60-80 s   held at 140 mL (the view must stay centred on the larger lumen).
#   80-95 s   withdraw -80 mL back to 60 mL: the surface drops 3.2 mm, the force dips (to 2.2 N
#             with the bare loop).
#   95-120 s  held at 60 mL: the view must survive the return.
syringe:
  initial_ml: 60.0
  capacity_ml: 500.0
  events:
    - {t_s: 45.0, volume_ml: 80.0, duration_s: 15.0}
    - {t_s: 80.0, volume_ml: -80.0, duration_s: 15.0}

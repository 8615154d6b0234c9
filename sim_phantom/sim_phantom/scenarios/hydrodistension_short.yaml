# hydrodistension.yaml shortened for a ~60 s CI demo run (scene:=bladder_phantom; from home or an
# easy blind start): the same 60 -> 140 -> 60 mL cycle, compressed.
#   0-20 s    60 mL: the force loop makes contact and the view is found or held (a bare
#             admittance loop from 5 mm above touches at ~7 s and reads ~2.5 N at 20 s: its time
#             constant on this gel is B_z / 0.64 N/mm = 7 s).
#   20-30 s   fill +80 mL (8 mL/s): the surface lifts 3.2 mm at 0.32 mm/s; the bare loop peaks
#             at 3.9 N (still under the 4.5 N warning).
#   30-38 s   held at 140 mL.
#   38-48 s   withdraw -80 mL (the bare loop dips to 2.0 N).
#   48-60 s   held at 60 mL.
syringe:
  initial_ml: 60.0
  capacity_ml: 500.0
  events:
    - {t_s: 20.0, volume_ml: 80.0, duration_s: 10.0}
    - {t_s: 38.0, volume_ml: -80.0, duration_s: 10.0}

# A phantom_sim syringe schedule for the dynamic bladder phantom (scene:=bladder_phantom): the
# lumen starts at 60 mL, is filled to 140 mL over 40 s (hydro-distension), held, and emptied.
syringe:
  initial_ml: 60.0
  capacity_ml: 500.0
  events:
    - {t_s: 20.0, volume_ml: 80.0, duration_s: 40.0}
    - {t_s: 80.0, volume_ml: -80.0, duration_s: 40.0}

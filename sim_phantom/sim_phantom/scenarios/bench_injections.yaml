# A phantom_sim syringe schedule for the force bench (phantom_sim syringe_schedule:=
# bench_injections.yaml): after 60 s of contact, three 40 mL injections and withdrawals.
syringe:
  initial_ml: 0.0
  capacity_ml: 500.0
  events:
    - {t_s: 60.0, volume_ml: 40.0, duration_s: 1.0}
    - {t_s: 70.0, volume_ml: -40.0, duration_s: 1.0}
    - {t_s: 80.0, volume_ml: 40.0, duration_s: 1.0}
    - {t_s: 90.0, volume_ml: -40.0, duration_s: 1.0}
    - {t_s: 100.0, volume_ml: 40.0, duration_s: 1.0}
    - {t_s: 110.0, volume_ml: -40.0, duration_s: 1.0}

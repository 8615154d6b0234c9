# Beam-axis admittance (paper Sec. III-F): v_z = (F* - |F|) / B_z, +z into tissue.
force_admittance:
  ros__parameters:
    force_target_n: 3.0              # F*, 0.5-4.0 N, settable at run time
    enabled: true                    # false: v_z = 0 (the loop-off arm of the syringe tests)
    damping_n_s_per_m: 4488.0        # 12 s time constant on the 0.374 N/mm bench
    dead_band_n: 0.05
    max_speed_m_s: 0.002
    probe_frame: probe
    cmd_min_period_s: 0.007          # at most one command per 7 ms of wrench stamps (1 kHz sensor)

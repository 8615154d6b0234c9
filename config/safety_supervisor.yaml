# Safety supervisor (paper Sec. III-F, Fig. 4c). Every value is read-only at run time and bounded
# by hard limits in safety_supervisor/params.py: this file can make the envelope stricter, never
# laxer (warn <= 4.5 N, retreat <= 5 N, linear caps <= 20 mm/s, angular <= 15 deg/s).
safety_supervisor:
  ros__parameters:
    rate_hz: 125.0                   # FR5 servo period 8 ms
    state_rate_hz: 10.0
    warn_force_n: 4.5                # block motion into tissue (+z) at or above
    retreat_force_n: 5.0             # forced -z retreat at or above, until |F| < warn_force_n
    retreat_speed_m_s: 0.005
    max_linear_speed_m_s: 0.01       # per-axis output caps
    max_angular_speed_rad_s: 0.0873  # 5 deg/s (DIMC's own rate limit is 3 deg/s)
    reject_linear_speed_m_s: 0.05    # inputs beyond these are out of range: retreat
    reject_angular_speed_rad_s: 0.5
    wrench_timeout_s: 0.05           # ft/wrench arrives every 8 ms or faster
    dimc_timeout_s: 0.35             # DIMC publishes at 10 Hz
    admittance_timeout_s: 0.1        # force/cmd_vz follows every wrench
    retreat_max_travel_m: 0.03       # bound on a retreat caused by lost inputs
    probe_frame: probe

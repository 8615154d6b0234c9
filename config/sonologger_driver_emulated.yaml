# sonologger_driver without hardware: the IMU-board emulator on a pty and simulated frames.
# Same node and parameters as config/sonologger_driver.yaml (see there).
sonologger_driver:
  ros__parameters:
    transport: pty_emulator          # the in-process board emulator on a pty (no hardware)
    device: /dev/ttyUSB0             # prefer /dev/serial/by-id/...: stable across replugs
    baudrate: 115200                 # 200 Hz x 23 B = 46 kbit/s with 8N1; USB CDC ignores it
    imu_rate_hz: 200.0               # the board's nominal rate (fusion sample rate)
    fusion_gain: 0.5                 # imufusion AHRS gain
    fusion_accel_rejection_deg: 10.0 # ignore the accelerometer while the probe accelerates
    fusion_rejection_timeout_s: 5.0
    gyro_offset_correction: false    # imufusion Bias (learns the gyro offset while still)
    imu_frame_id: sonologger_imu     # the board frame S; R_PS (board -> probe) is applied downstream
    tilt_std_deg: 2.5                # orientation covariance roll/pitch; heading variance pi^2
    gyro_noise_rad_s: 0.0025         # angular_velocity covariance (std per axis)
    accel_noise_m_s2: 0.015          # linear_acceleration covariance (std per axis)
    data_timeout_s: 0.5              # no valid sample this long: link lost, re-open
    reconnect_min_s: 0.1             # re-open back-off: doubles from min to max
    reconnect_max_s: 2.0
    status_rate_hz: 2.0
    frame_source: sim                # synthetic frames of the simulator (fixed probe-on-phantom scene)
    frame_source_uri: ''             # device index ('0') or path, file, folder; sim: 'seed=N'
    frame_rate_hz: 10.0              # pacing of file, folder and sim frames (devices pace themselves)
    frame_loop: true                 # restart a file or folder at its end
    layout: polar                    # polar (rows = depth samples, cols = beams from -x) | sector
    image_frame_id: probe
    emulator_profile: rock           # pty_emulator motion: static | rock | spin
    emulator_seed: 0

# ft_driver without hardware: the PX6D emulator on a pty (in-process), read through pyserial.
# Same node and parameters as config/ft_driver.yaml (see there).
ft_driver:
  ros__parameters:
    transport: pty_emulator          # the in-process PX6D emulator on a pty (no hardware)
    device: /dev/ttyACM0             # unused by pty_emulator
    baudrate: 921600
    rate_hz: 1000.0
    axes: x,y,z
    frame_id: probe
    tare_at_start: true
    retare_on_reconnect: true        # the emulated probe is always in the air when it returns
    tare_samples: 100
    tare_ack_timeout_s: 0.1
    tare_timeout_s: 1.0
    data_timeout_s: 0.1
    reconnect_min_s: 0.1
    reconnect_max_s: 2.0
    status_rate_hz: 2.0
    emulator_mount: x,y,z
    emulator_seed: 0

# ft_driver on the simulated cart (stack sim_force_sensor): the PX6D that phantom_sim serves on a
# pty, read as a serial device, gravity-compensated with the simulator probe's payload (the
# values of config/fr5_bridge.yaml). Otherwise as config/ft_driver.yaml.
# F/T driver: the PaXini PX6D six-axis sensor over USB CDC-ACM serial (921600 baud, 6 x float32
# at 1 kHz). Publishes ft/wrench (geometry_msgs/WrenchStamped, probe frame, pressing reads +z)
# at the sensor's rate, serves ft/tare (std_srvs/Trigger: probe in the air!), status on
# ft/status (diagnostic_msgs/DiagnosticArray). Everything is read-only.
# Real sensor: ft_driver --ros-args --params-file config/ft_driver.yaml -p device:=/dev/ttyACM0
# Emulator:    ... -p transport:=pty_emulator (or config/ft_driver_emulated.yaml)
ft_driver:
  ros__parameters:
    transport: serial                # serial | pty_emulator (in-process PX6D emulator on a pty)
    device: /tmp/rus-sim-px6d/ttyPX6D0   # phantom_sim_sensor's ft_sensor_link
    baudrate: 921600                 # the authors' rate; 1 kHz x 30 B = 300 kbit/s (CDC-ACM ignores it)
    rate_hz: 1000.0                  # the sensor's nominal rate (stamp spacing of a batch)
    axes: x,y,z                      # sensor axis of each probe axis (NOT verified on the cart: see README)
    frame_id: probe
    tare_at_start: true              # tare before the first ft/wrench: start with the probe in the air
    retare_on_reconnect: false       # false: after a replug hold ft/wrench until ft/tare (in the air)
    tare_samples: 100                # host zero: the mean of 0.1 s after the sensor's ACK
    tare_ack_timeout_s: 0.1          # no ACK by then: the host zero alone
    tare_timeout_s: 1.0
    data_timeout_s: 0.3              # the simulated sensor runs on the world's clock, which a loaded
                                     # 2-core machine stalls for tens of ms (a real one: 0.1)
    reconnect_min_s: 0.1             # re-open back-off: doubles from min to max
    reconnect_max_s: 2.0
    status_rate_hz: 2.0
    payload_mass_kg: 0.3002          # the simulator probe (config/fr5_bridge.yaml); 0 = off
    payload_cog_x_mm: 0.0
    payload_cog_y_mm: 0.0
    payload_cog_z_mm: -87.5
    emulator_mount: x,y,z            # pty_emulator only: the emulated sensor's mounting
    emulator_seed: 0

# phantom_sim on the paper's cart (stack sim_force_sensor): the force bench, and the PX6D F/T
# sensor served on a pty (fed by the world's F/T at 1 kHz) for ft_driver. Otherwise as
# config/phantom_sim.yaml.
# phantom_sim: the simulated hardware (MuJoCo world + FR5 controller emulator). See
# sim_phantom/sim_phantom/params.py for every parameter and models/README.md for the numbers.
phantom_sim:
  ros__parameters:
    scene: force_bench            # force_bench | bladder_phantom
    seed: 0                       # F/T bias and noise of this session
    syringe_schedule: ''          # scenario YAML (path or a file in sim_phantom/sim_phantom/scenarios/)
    start_pose: ''                # '' = home keyframe; pose1 .. pose8: blind starts, bladder_phantom only
    host: 127.0.0.1               # the emulator binds loopback unless told otherwise
    rpc_port: 20003
    state_port: 20004
    cmd_port: 8080
    state_period_ms: 8
    truth_rate_hz: 100.0
    us_rate_hz: 0.0               # no B-mode frames: nothing images the force bench
    ft_sensor_link: /tmp/rus-sim-px6d/ttyPX6D0   # the sensor's stable path (ft_driver_sim's device)
    ft_sensor_rate_hz: 1000.0     # the PX6D's rate (ft_driver_sim's rate_hz must match)

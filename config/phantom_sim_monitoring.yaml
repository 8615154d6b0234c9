# phantom_sim for the monitoring main job (scripts/demo): the dynamic bladder phantom, the probe
# 5 mm above the gel at a blind pose (lumen out of view; sim_phantom/blind_poses.py), no syringe
# schedule: monitor_console fills and withdraws once the view is held. sim/truth at 10 Hz:
# only monitor_console's syringe column reads it, and on 2 cores the 100 Hz of the force bench
# costs the real-time processes CPU. Same node and parameters as config/phantom_sim.yaml.
phantom_sim:
  ros__parameters:
    scene: bladder_phantom
    seed: 0
    syringe_schedule: ''
    start_pose: pose2
    host: 127.0.0.1
    rpc_port: 20003
    state_port: 20004
    cmd_port: 8080
    state_period_ms: 8
    truth_rate_hz: 10.0
    us_rate_hz: 10.0

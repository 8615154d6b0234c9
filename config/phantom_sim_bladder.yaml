# phantom_sim on the dynamic bladder phantom (the gel block with its syringe-filled lumen), for
# the perception and F* stacks. Same node and parameters as config/phantom_sim.yaml.
phantom_sim:
  ros__parameters:
    scene: bladder_phantom
    seed: 0
    syringe_schedule: ''          # e.g. hydrodistension.yaml (sim_phantom/sim_phantom/scenarios/)
    start_pose: ''                # '' = home, 5 mm above the lumen; pose1 .. pose8: blind starts
    host: 127.0.0.1
    rpc_port: 20003
    state_port: 20004
    cmd_port: 8080
    state_period_ms: 8
    truth_rate_hz: 100.0
    us_rate_hz: 10.0

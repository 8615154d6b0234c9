# Executables scripts/run_nodes knows, and the named stacks it can start.
# Each node runs as its own process with --ros-args --params-file config/<node>.yaml.
# rt_priority: N runs a node under SCHED_FIFO priority N where permitted (root, CAP_SYS_NICE or
# an rtprio limit), else with a warning under the default scheduler. The supervisor gets it: on a
# loaded 2-core machine it halves its p99 reaction time (benchmarks/supervisor_latency.py).
nodes:
  safety_supervisor: {package: safety_supervisor, executable: safety_supervisor, rt_priority: 50}
  force_admittance: {package: force_admittance, executable: force_admittance}
  safety_ramp_demo: {package: safety_supervisor, executable: safety_ramp_demo, params: false}
  phantom_sim: {package: sim_phantom, executable: phantom_sim}
  # The servo loop: below the supervisor, above everything that is not real-time.
  fr5_bridge: {package: fr5_bridge, executable: fr5_bridge, rt_priority: 45}
  force_console: {package: experiments, executable: force_console, params: false}
  # The same simulator on the bladder phantom (config/phantom_sim_bladder.yaml).
  phantom_sim_bladder: {package: sim_phantom, executable: phantom_sim}
  # ... and set up for the monitoring main job (config/phantom_sim_monitoring.yaml).
  # The simulated hardware keeps its 1 kHz world and 8 ms state push as a real controller does
  # on its own CPU: on 2 cores the seven Python processes of the monitoring stack need it.
  phantom_sim_monitoring: {package: sim_phantom, executable: phantom_sim, rt_priority: 40}
  us_perception: {package: us_perception, executable: us_perception}
  fstar_search: {package: us_perception, executable: fstar_search}
  sonologger_driver: {package: sonologger_driver, executable: sonologger_driver}
  # The driver on the board emulator and simulated frames (config/sonologger_driver_emulated.yaml).
  sonologger_driver_emulated: {package: sonologger_driver, executable: sonologger_driver}
  # The PaXini PX6D six-axis F/T sensor over USB serial (ft_driver/README.md), and the driver
  # on its pty emulator (config/ft_driver_emulated.yaml).
  ft_driver: {package: ft_driver, executable: ft_driver}
  ft_driver_emulated: {package: ft_driver, executable: ft_driver}
  # The simulated cart as the paper's: phantom_sim serving the PX6D on a pty, ft_driver reading
  # it as a serial device, the bridge publishing no wrench (config/*_sensor.yaml, ft_driver_sim).
  # The world feeds the sensor on its own clock, so it gets the priority the monitoring
  # world has: at normal priority the SCHED_FIFO driver, bridge and supervisor starved it to
  # RTF 0.5 on 2 cores, and its stalls stopped the sensor's stream.
  phantom_sim_sensor: {package: sim_phantom, executable: phantom_sim, rt_priority: 40}
  ft_driver_sim: {package: ft_driver, executable: ft_driver, rt_priority: 45}
  fr5_bridge_sensor: {package: fr5_bridge, executable: fr5_bridge, rt_priority: 45}
  bag_recorder: {package: rus_bag, executable: bag_recorder}
  bag_player: {package: rus_bag, executable: bag_player}
  dimc_controller: {package: dimc_controller, executable: dimc_controller}
  # The 60 s self-probe takes DIMC's place on dimc/cmd_twist; writes config/self_probe.yaml.
  dimc_self_probe: {package: dimc_controller, executable: dimc_self_probe, params: false}
  monitor_console: {package: experiments, executable: monitor_console, params: false}
  # The operator's console: rerun web viewer and Foxglove server (config/operator_console.yaml).
  operator_console: {package: operator_console, executable: operator_console}

stacks:
  # The force envelope: the supervisor and the admittance loop.
  safety: [safety_supervisor, force_admittance]
  # The safety stack reacting to a scripted force ramp (no robot).
  safety_demo: [safety_supervisor, force_admittance, safety_ramp_demo]
  # The simulated robot on the force bench: world + FR5 emulator, bridge, admittance, supervisor.
  sim_force: [phantom_sim, fr5_bridge, safety_supervisor, force_admittance]
  # The same with the wrench from the F/T sensor at 1 kHz (ft_driver), as on the paper's cart.
  sim_force_sensor: [phantom_sim_sensor, ft_driver_sim, fr5_bridge_sensor, safety_supervisor,
                     force_admittance]
  # The force-bench demo (scripts/force_demo): sim_force brought into contact, holding F*.
  sim_force_demo: [phantom_sim, fr5_bridge, safety_supervisor, force_admittance, force_console]
  # Perception on the simulated phantom's frames (no robot motion).
  sim_perception: [phantom_sim_bladder, us_perception]
  # The F* search of Sec. III-F on the simulated bladder phantom; ends when fstar_search does.
  sim_fstar: [phantom_sim_bladder, fr5_bridge, safety_supervisor, force_admittance, us_perception,
              fstar_search]
  # A Sonologger session without hardware: emulated board + simulated frames, perception, and the
  # recorder writing the session bag (config/bag_recorder.yaml: ./bags/<time>).
  sonologger_session_demo: [sonologger_driver_emulated, us_perception, bag_recorder]
  # Contact-adaptive monitoring of the bladder phantom: the whole stack, DIMC over the
  # admittance loop, the supervisor over both.
  sim_monitoring: [phantom_sim_monitoring, fr5_bridge, safety_supervisor, force_admittance,
                   us_perception, dimc_controller]
  # Main job of the README (scripts/demo): sim_monitoring with its live line and verdict.
  sim_monitoring_demo: [phantom_sim_monitoring, fr5_bridge, safety_supervisor, force_admittance,
                        us_perception, dimc_controller, monitor_console]
  # sim_monitoring watched through the operator console (rerun web viewer, Foxglove).
  sim_monitoring_console: [phantom_sim_monitoring, fr5_bridge, safety_supervisor, force_admittance,
                           us_perception, dimc_controller, operator_console]
  # The robot self-probe on the bladder phantom, the lumen in view (home pose).
  sim_self_probe: [phantom_sim_bladder, fr5_bridge, safety_supervisor, force_admittance,
                   us_perception, dimc_self_probe]

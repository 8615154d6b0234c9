# Executables scripts/run_nodes knows, and the named stacks it can start.
# Each node runs as its own process with --ros-args --params-file config/<node>.yaml.
nodes:
  safety_supervisor: {package: safety_supervisor, executable: safety_supervisor}
  force_admittance: {package: force_admittance, executable: force_admittance}
  safety_ramp_demo: {package: safety_supervisor, executable: safety_ramp_demo, params: false}

stacks:
  # The force envelope: the supervisor and the admittance loop.
  safety: [safety_supervisor, force_admittance]
  # Main job of the README: the safety stack reacting to a scripted force ramp.
  safety_demo: [safety_supervisor, force_admittance, safety_ramp_demo]

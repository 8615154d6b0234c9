# FR5 bridge: the one robot interface (XML-RPC 20003 + state push 20004), same code for the
# emulator and the arm. Executes only safety/cmd_twist, as ServoCart mode-2 (tool-frame)
# increments, under its own watchdog. Everything here is read-only at run time.
fr5_bridge:
  ros__parameters:
    backend: sim                     # sim: 127.0.0.1; fr5: 192.168.58.2 (teach port)
    host: ''                         # non-empty overrides the backend's address
    rpc_port: 20003
    state_port: 20004
    rpc_timeout_s: 0.5               # socket timeout of one XML-RPC call
    cmd_period_s: 0.008              # servo period = ServoCart cmdT
    state_period_ms: 8               # SetRobotRealtimeStateSamplePeriod at activation (1-100)
    tool_x_mm: 0.0                   # probe TCP in the flange frame (SetToolCoord t_coord):
    tool_y_mm: 0.0                   # the sim probe's face is 185 mm along flange z,
    tool_z_mm: 185.0                 # axes = flange axes (x lateral, y elevational, z beam)
    tool_rx_deg: 0.0
    tool_ry_deg: 0.0
    tool_rz_deg: 0.0
    tool_id: 1                       # tool coordinate number 1-15
    max_step_mm: 0.08                # per 8 ms step = 10 mm/s (the supervisor's clamp)
    max_step_deg: 0.04               # per 8 ms step = 5 deg/s
    max_step_delta_mm: 0.008         # step-to-step change: 0 -> 10 mm/s in 80 ms
    max_step_delta_deg: 0.004
    cmd_timeout_s: 0.05              # ~6 supervisor periods without safety/cmd_twist: stop
    state_timeout_s: 0.05            # ~6 state periods without a valid frame: stop
    status_rate_hz: 10.0
    probe_frame: probe
    base_frame: fr5_base
    tare_at_start: true              # FT_SetZero in the first activation (probe free of contact);
                                     # no ft/wrench before it
    auto_enable: true                # activate at start, after link loss or a cleared fault
    wrench_source: controller        # controller: publish the controller's F/T on ft/wrench;
                                     # sensor: ft_driver publishes it (one source per stack)
    # Gravity compensation of ft/wrench (0 kg = off): what the F/T sensor carries and its centre
    # of mass relative to the probe TCP, in the probe frame. These are the simulator probe's,
    # identified by `fr5_payload_identify --lift-mm 80 --yes --write config/fr5_bridge.yaml`
    # against the force_bench world (seed 0, as phantom_sim serves it; residuals 0.003 N,
    # 0.0003 N m rms over 7 poses). The model has 0.300 kg below the F/T site, 87.5 mm above
    # the face. Re-identify on the real arm (probe, mount and cable).
    payload_mass_kg: 0.3002
    payload_cog_x_mm: 0.0
    payload_cog_y_mm: 0.0
    payload_cog_z_mm: -87.5

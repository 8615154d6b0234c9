# operator_console (operator_console/README.md). Read-only by default; the operator's actions
# (enable, stop, tare, F*) only with allow_actions: true, on the Foxglove server.
operator_console:
  ros__parameters:
    rerun_spawn: false          # the native viewer (needs a display)
    rerun_web: true             # the web viewer: http://127.0.0.1:9090 (printed at start-up)
    rerun_host: 127.0.0.1
    rerun_web_port: 9090
    rerun_grpc_port: 9876
    rrd_path: ''                # e.g. session.rrd
    foxglove: true              # ws://127.0.0.1:8765 (Foxglove: Open connection, Foxglove WebSocket)
    foxglove_host: 127.0.0.1
    foxglove_port: 8765
    allow_actions: false
    action_timeout_s: 5.0
    recording_name: operator_console

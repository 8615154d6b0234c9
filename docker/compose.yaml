# The simulated monitoring graph with the operator console, in one container:
#   docker compose -f docker/compose.yaml up --build
# then, on this machine: the rerun web viewer at http://127.0.0.1:9090 (the URL with the data
# address is in the log: "serving http://..."), Foxglove at ws://127.0.0.1:8765 (layout:
# operator_console/layouts/foxglove.json). Inside the container the console binds all
# interfaces so the published ports reach it; the ports are published on the host's loopback
# only, as the console binds loopback outside a container (operator_console/README.md).
services:
  sim:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: rus-stack
    command:
      - scripts/run_nodes
      - --stack
      - sim_monitoring_console
      - -p
      - operator_console:rerun_host:=0.0.0.0
      - -p
      - operator_console:foxglove_host:=0.0.0.0
    environment:
      ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
    ports:
      - "127.0.0.1:9090:9090"    # rerun web viewer (HTTP)
      - "127.0.0.1:9876:9876"    # rerun data (gRPC), read by the web viewer
      - "127.0.0.1:8765:8765"    # Foxglove WebSocket

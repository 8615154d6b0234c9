# The simulated stack in a container: Python 3.11 (the ROS 2 Jazzy PyPI wheels need it), cmake and
# a C++ compiler for rus_interfaces, Node.js >= 20 with npm for the Foxglove decoding test
# (test_tools/js; Debian trixie ships 20, bookworm only 18), Chromium for the console's web
# viewer test, then the project's scripts/setup (the one .ci/run runs, test/test_docker.py).
#   docker build -f docker/Dockerfile -t rus-stack .
#   docker run --rm rus-stack                      # the main job (scripts/demo)
#   docker run --rm rus-stack scripts/test         # every check
#   docker compose -f docker/compose.yaml up       # the graph with the operator console
# For a real FR5 on the lab network, run with --network host and the bridge on backend:=fr5.
FROM python:3.11-slim-trixie

RUN apt-get update \
    && apt-get install -y --no-install-recommends cmake g++ make nodejs npm chromium \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /rus
COPY . /rus
RUN PYTHON=python3.11 scripts/setup

ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
CMD ["scripts/demo"]

"""docker/ stays the CI's set-up: the image runs the same scripts/setup that .ci/run runs (via
scripts/test), on the Python that setup needs, with the system tools setup needs; the compose
file starts a stack that exists, with the console, its ports published on loopback only. (No
image is built here: docker/README.md says why.)"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCKERFILE = ROOT / 'docker' / 'Dockerfile'


def instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) of the Dockerfile, continuation lines joined."""
    text = re.sub(r'\\\n', ' ', DOCKERFILE.read_text())
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith('#'):
            word, _, rest = line.partition(' ')
            out.append((word.upper(), rest.strip()))
    return out


def test_ci_and_the_image_run_the_same_setup():
    assert re.search(r'^exec scripts/test\b', (ROOT / '.ci' / 'run').read_text(), re.M)
    assert re.search(r'^"\$ROOT/scripts/setup"$', (ROOT / 'scripts' / 'test').read_text(), re.M)
    steps = instructions()
    runs = [args for word, args in steps if word == 'RUN']
    assert any(re.search(r'(^|\s)scripts/setup(\s|$)', r) for r in runs), runs
    copy = [i for i, (word, args) in enumerate(steps) if word == 'COPY' and args == '. /rus']
    setup = [i for i, (word, args) in enumerate(steps)
             if word == 'RUN' and 'scripts/setup' in args]
    assert copy and setup and copy[0] < setup[0], 'the whole tree is copied before setup runs'


def test_the_image_has_what_setup_needs():
    steps = instructions()
    base = next(args for word, args in steps if word == 'FROM')
    # scripts/setup needs Python 3.11 (the ROS 2 Jazzy wheels are built for it).
    assert 'Python 3.11 is required' in (ROOT / 'scripts' / 'setup').read_text()
    assert base.startswith('python:3.11'), base
    # trixie: Node.js 20 (test_tools/js needs >= 20; bookworm ships 18).
    assert 'trixie' in base, base
    apt = ' '.join(args for word, args in steps if word == 'RUN' and 'apt-get install' in args)
    for pkg in ('cmake', 'g++', 'make', 'nodejs', 'npm', 'chromium'):
        assert re.search(rf'(^|\s){re.escape(pkg)}(\s|$)', apt), pkg
    ignored = (ROOT / '.dockerignore').read_text().split()
    assert {'.venv', 'build', 'test_tools/js/node_modules'} <= set(ignored)


def test_compose_starts_the_console_stack_on_loopback_ports():
    compose = yaml.safe_load((ROOT / 'docker' / 'compose.yaml').read_text())
    svc = compose['services']['sim']
    assert svc['build']['dockerfile'] == 'docker/Dockerfile'
    cmd = svc['command']
    stacks = yaml.safe_load((ROOT / 'config' / 'stacks.yaml').read_text())['stacks']
    stack = cmd[cmd.index('--stack') + 1]
    assert 'operator_console' in stacks[stack] and 'safety_supervisor' in stacks[stack]
    console = yaml.safe_load((ROOT / 'config' / 'operator_console.yaml').read_text())
    p = console['operator_console']['ros__parameters']
    published = {}
    for spec in svc['ports']:
        host, host_port, container_port = spec.split(':')
        assert host == '127.0.0.1', spec
        published[int(container_port)] = int(host_port)
    assert set(published) == {p['rerun_web_port'], p['rerun_grpc_port'], p['foxglove_port']}
    # Inside the container the servers bind every interface, so the published ports reach them.
    assert 'operator_console:rerun_host:=0.0.0.0' in cmd
    assert 'operator_console:foxglove_host:=0.0.0.0' in cmd

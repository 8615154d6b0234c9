"""The operator console shows what the graph published: a lockstep episode's bag (pose 2, DIMC,
Find -> Hold, with its frames) through the console offline (``--bag``) and replayed by bag_player
into the live console node; the ``.rrd`` read back with rerun's own reader (``rerun.chunk``) and
checked against the bag (image count, every dx at its stamp and the last one, the DIMC mode
changes). During the replay a Foxglove WebSocket client (the protocol foxglove-sdk serves,
subprotocol ``foxglove.sdk.v1``, the successor of ``foxglove.websocket.v1``) subscribes, and
the CDR it receives is decoded with Foxglove's own ros2msg parser and CDR reader
(test_tools/js/decode_cdr.mjs) into the bag's values.
"""

from __future__ import annotations

import base64
import json
import shutil
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from experiments.live import free_tcp_ports

pytestmark = pytest.mark.graph
ROOT = Path(__file__).resolve().parents[1]
DECODE_CDR = ROOT / 'test_tools' / 'js' / 'decode_cdr.mjs'
MODE_NAMES = {0: 'IDLE', 1: 'FIND', 2: 'HOLD', 3: 'HOME', 4: 'RETURN'}


def rrd_columns(rrd: Path, entity: str, column: str) -> list[tuple[int, object]]:
    """(ros_time ns, value) of ``entity``'s ``column``, time-ordered, read with rerun's API."""
    out = []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path != entity or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if column not in batch.schema.names:
            continue
        times = batch.column('ros_time').cast('int64').to_pylist()
        out += list(zip(times, batch.column(column).to_pylist(), strict=True))
    return sorted(out, key=lambda tv: tv[0])


def shown(rrd: Path) -> dict:
    dx = {t: v[0] for t, v in rrd_columns(rrd, '/features/dx', 'Scalars:scalars')}
    events = [v[0] for _, v in rrd_columns(rrd, '/dimc/events', 'TextLog:text')]
    return {'images': len(rrd_columns(rrd, '/us/image', 'Image:buffer')), 'dx': dx,
            'modes': [e.split(':')[0].split(' ')[0] for e in events]}


def test_a_bag_written_as_rrd_offline_shows_every_message(console_episode, tmp_path):
    episode = console_episode
    rrd = tmp_path / 'episode.rrd'
    proc = subprocess.run([sys.executable, '-m', 'operator_console.node', '--bag',
                           str(episode['bag']), '--rrd', str(rrd)],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads(proc.stdout)
    assert summary['dropped'] == {} and not summary['truncated'], summary
    got = shown(rrd)
    assert got['images'] == summary['images'] == episode['images']
    assert got['dx'] == episode['dx']
    assert got['dx'][max(got['dx'])] == episode['dx'][max(episode['dx'])] == summary['last_dx']
    assert got['modes'] == episode['modes']


def foxglove_connect(url: str, timeout_s: float):
    """A Foxglove WebSocket connection (foxglove-sdk's subprotocol, or the older one), retried
    until the server listens or ``timeout_s`` passes."""
    from websockets.sync.client import connect
    end = time.monotonic() + timeout_s
    while True:
        try:
            return connect(url, open_timeout=2.0, max_size=None,
                           subprotocols=['foxglove.sdk.v1', 'foxglove.websocket.v1'])
        except OSError:
            if time.monotonic() > end:
                raise
            time.sleep(0.2)


class FoxgloveClient(threading.Thread):
    """A Foxglove WebSocket client: takes the server's advertisement, subscribes to ``topics``
    and keeps the binary MessageData payloads per topic."""

    def __init__(self, url: str, topics: list[str]) -> None:
        super().__init__(daemon=True)
        self.url, self.topics = url, topics
        self.channels: dict[str, dict] = {}
        self.messages: dict[str, list[bytes]] = {t: [] for t in topics}
        self.error: str | None = None
        self.stop = threading.Event()

    def run(self) -> None:
        from websockets.exceptions import ConnectionClosedOK
        try:
            ws = foxglove_connect(self.url, 60.0)    # the server starts with the console node
            subs: dict[int, str] = {}
            with ws:
                while not self.stop.is_set():
                    try:
                        frame = ws.recv(timeout=0.5)
                    except TimeoutError:
                        continue
                    except ConnectionClosedOK:       # the console stopped at the bag's end
                        break
                    if isinstance(frame, str):
                        msg = json.loads(frame)
                        if msg.get('op') == 'advertise':
                            request = []
                            for ch in msg['channels']:
                                self.channels[ch['topic']] = ch
                                if ch['topic'] in self.topics:
                                    sub_id = len(subs) + 1
                                    subs[sub_id] = ch['topic']
                                    request.append({'id': sub_id, 'channelId': ch['id']})
                            if request:
                                ws.send(json.dumps({'op': 'subscribe',
                                                    'subscriptions': request}))
                    elif frame[0] == 0x01:               # MessageData
                        sub_id, _log_time = struct.unpack_from('<IQ', frame, 1)
                        self.messages[subs[sub_id]].append(bytes(frame[13:]))
        except Exception as exc:                         # reported by the test
            self.error = f'{type(exc).__name__}: {exc}'


def foxglove_decode(channels: list[dict]) -> dict:
    node = shutil.which('node')
    if node is None or not (ROOT / 'test_tools' / 'js' / 'node_modules').is_dir():
        pytest.fail('node and test_tools/js/node_modules are needed: run scripts/setup')
    proc = subprocess.run([node, str(DECODE_CDR)], input=json.dumps({'channels': channels}),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.timeout(300)
def test_a_replayed_bag_reaches_rerun_and_foxglove_as_recorded(console_episode, start_stack,
                                                               tmp_path):
    episode = console_episode
    rrd = tmp_path / 'live.rrd'
    port, = free_tcp_ports(1)
    topics = ['/us/features', '/dimc/state', '/safety/state']
    client = FoxgloveClient(f'ws://127.0.0.1:{port}', topics)
    stack = start_stack('bag_player', 'operator_console', '--until', 'bag_player',
                        '-p', f'bag_player:bag:={episode["bag"]}',
                        '-p', 'bag_player:topics:=/us/image_raw,/us/features,/dimc/state,'
                              '/force/state,/safety/state,/fr5/tcp_pose',
                        '-p', f'operator_console:rrd_path:={rrd}',
                        '-p', 'operator_console:rerun_web:=false',
                        '-p', f'operator_console:foxglove_port:={port}',
                        # Every played topic matched by the console, then 2 s for the client.
                        '-p', 'bag_player:wait_for_subscribers:=6',
                        '-p', 'bag_player:delay_s:=2.0')
    client.start()
    try:
        code = stack.proc.wait(timeout=240)
    except subprocess.TimeoutExpired:
        pytest.fail('the replay did not finish:\n' + stack.log('bag_player')[-2000:])
    client.stop.set()
    client.join(timeout=5)
    assert code == 0, stack.log('operator_console')[-3000:] + stack.log('bag_player')[-2000:]
    assert 'read-only' in stack.log('operator_console')

    # rerun: what the live console logged is what the bag holds.
    got = shown(rrd)
    assert 0.9 * episode['images'] <= got['images'] <= episode['images'], \
        (got['images'], episode['images'])                  # sensor QoS: best effort
    assert len(got['dx']) >= 0.9 * len(episode['dx'])
    assert all(episode['dx'][t] == v for t, v in got['dx'].items())
    last = max(episode['dx'])
    assert got['dx'].get(last) == episode['dx'][last]        # the last frame's dx made it
    assert got['modes'] == episode['modes']

    # Foxglove: the advertised ROS 2 schemas decode the CDR the console served.
    assert client.error is None, client.error
    for t in topics:
        ch = client.channels[t]
        assert (ch['encoding'], ch['schemaEncoding']) == ('cdr', 'ros2msg'), ch
        assert client.messages[t], f'no {t} message reached the Foxglove client'
    decoded = foxglove_decode([
        {'topic': t, 'schemaName': client.channels[t]['schemaName'],
         'schema': client.channels[t]['schema'],
         'messages': [base64.b64encode(b).decode() for b in client.messages[t]]}
        for t in topics])
    for t in topics:
        assert decoded[t]['failed'] == 0, decoded[t]['first_error']
    features = decoded['/us/features']['decoded']
    assert len(features) >= 0.9 * len(episode['features'])
    for f in features:
        t = f['header']['stamp']['sec'] * 1_000_000_000 + f['header']['stamp']['nanosec']
        assert (f['area'], f['dx'], f['largest_component_fraction']) == episode['features'][t]
    fox_modes = []
    for s in decoded['/dimc/state']['decoded']:
        if not fox_modes or fox_modes[-1] != MODE_NAMES[s['mode']]:
            fox_modes.append(MODE_NAMES[s['mode']])
    assert fox_modes == episode['modes']


def foxglove_call(url: str, name: str, request: dict, timeout_s: float = 60.0) -> tuple[dict, dict]:
    """Call the Foxglove service ``name`` (JSON) as Foxglove's Service Call panel does: the
    server's advertiseServices, then a ServiceCallRequest (opcode 2); the response's JSON and
    the advertisement of every service."""
    end = time.monotonic() + timeout_s
    with foxglove_connect(url, timeout_s) as ws:
        services: dict = {}
        while name not in services:
            frame = ws.recv(timeout=max(0.1, end - time.monotonic()))
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get('op') == 'advertiseServices':
                    services.update({s['name']: s for s in msg['services']})
        encoding, payload = b'json', json.dumps(request).encode()
        ws.send(struct.pack('<BIII', 0x02, services[name]['id'], 7, len(encoding))
                + encoding + payload)
        while True:
            frame = ws.recv(timeout=max(0.1, end - time.monotonic()))
            if isinstance(frame, str) and json.loads(frame).get('op') == 'serviceCallFailure':
                pytest.fail(f'{name}: the server failed the call: {frame}')
            if isinstance(frame, bytes) and frame[0] == 0x03:
                _sid, call_id, n = struct.unpack_from('<III', frame, 1)
                assert call_id == 7
                return json.loads(frame[13 + n:]), services


def foxglove_services(url: str, wait_s: float = 3.0) -> dict:
    """The services a Foxglove server advertises within ``wait_s`` of connecting."""
    with foxglove_connect(url, 10.0) as ws:
        services: dict = {}
        end = time.monotonic() + wait_s
        while time.monotonic() < end:
            try:
                frame = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            if isinstance(frame, str) and json.loads(frame).get('op') == 'advertiseServices':
                services.update({s['name']: s for s in json.loads(frame)['services']})
        return services


@pytest.mark.timeout(240)
def test_operator_actions_only_with_the_flag_each_forwarded_and_logged(start_stack, rclpy_context,
                                                                      spin):
    read_only_port, port = free_tcp_ports(2)
    quiet = start_stack('safety_supervisor', 'force_admittance', 'operator_console',
                        '-p', 'operator_console:rerun_web:=false',
                        '-p', f'operator_console:foxglove_port:={read_only_port}')
    assert quiet.wait_log('operator_console', 'read-only', 60), quiet.log('operator_console')
    assert foxglove_services(f'ws://127.0.0.1:{read_only_port}') == {}
    quiet.stop()

    stack = start_stack('safety_supervisor', 'force_admittance', 'operator_console',
                        '-p', 'operator_console:rerun_web:=false',
                        '-p', 'operator_console:allow_actions:=true',
                        '-p', 'operator_console:action_timeout_s:=1.0',
                        '-p', f'operator_console:foxglove_port:={port}')
    assert stack.wait_log('operator_console', 'operator actions enabled', 60)
    url = f'ws://127.0.0.1:{port}'
    end = time.monotonic() + 30.0
    while True:             # until the console has discovered force_admittance's service
        ok, services = foxglove_call(url, 'force_admittance/set', {'force_target_n': 2.0})
        if ok['success'] or time.monotonic() > end:
            break
    assert set(services) == {'fr5/enable', 'fr5/stop', 'fr5/tare', 'force_admittance/set'}
    assert ok['success'], ok
    refused, _ = foxglove_call(url, 'force_admittance/set', {'force_target_n': 9.0})
    assert not refused['success'] and 'force_target_n' in json.dumps(refused), refused
    bad, _ = foxglove_call(url, 'fr5/enable', {'data': 'yes'})
    assert not bad['success'] and 'data must be true or false' in bad['message'], bad
    absent, _ = foxglove_call(url, 'fr5/tare', {})       # no bridge in this stack
    assert not absent['success'] and 'not available' in absent['message'], absent
    log = stack.log('operator_console')
    for text in ('operator action force_admittance/set {"force_target_n": 2.0}',
                 'operator action force_admittance/set {"force_target_n": 9.0}',
                 'operator action fr5/enable {"data": "yes"}', 'operator action fr5/tare {}'):
        assert text in log, (text, log[-3000:])
    # The accepted F* reached the admittance loop; the refused one did not.
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter_client import AsyncParameterClient
    node = rclpy.create_node('action_probe')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    client = AsyncParameterClient(node, 'force_admittance')
    assert client.wait_for_services(timeout_sec=20)
    future = client.get_parameters(['force_target_n'])
    assert spin(ex, future.done, 20)
    assert future.result().values[0].double_value == 2.0
    node.destroy_node()

"""The rerun web viewer the console serves renders the ultrasound image: a lockstep episode's bag
replayed into the live console (``rerun_web``), the served page opened in headless Chromium
(the Debian package, software WebGL) over the DevTools protocol, and the screenshot's image panel
compared with the last frame of the bag: the panel's non-background pixels, cropped and resized,
correlate with that frame (Pearson r on lightly blurred grey levels). A page that loaded but
drew no image, or drew another one, fails. No screenshot is kept.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import cv2
import numpy as np
import pytest

from experiments.live import free_tcp_ports
from rus_bag import BagReader

pytestmark = pytest.mark.graph
ROOT = Path(__file__).resolve().parents[1]
# The last frame drawn gives r 0.99; the episode's first frame (before contact) 0.29 and one from
# the middle of the Find sweep 0.85 against the same screenshot.
MIN_CORRELATION = 0.9
WINDOW = (1280, 800)


class Chromium:
    """Headless Chromium driven over the DevTools protocol (CDP), one page."""

    def __init__(self) -> None:
        exe = shutil.which('chromium') or shutil.which('chromium-browser')
        if exe is None:
            pytest.fail('chromium is not installed: run scripts/setup (it installs the Debian '
                        'chromium package)')
        self.port, = free_tcp_ports(1)
        self.profile = tempfile.mkdtemp(prefix='chromium-')
        self.proc = subprocess.Popen(
            [exe, '--headless=new', '--no-sandbox', '--enable-unsafe-swiftshader',
             '--use-angle=swiftshader', f'--window-size={WINDOW[0]},{WINDOW[1]}',
             f'--remote-debugging-port={self.port}', f'--user-data-dir={self.profile}',
             '--no-first-run', 'about:blank'],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        end = time.monotonic() + 30.0
        while True:
            try:
                with urllib.request.urlopen(f'http://127.0.0.1:{self.port}/json/list') as r:
                    page = next(t for t in json.load(r) if t['type'] == 'page')
                break
            except (OSError, StopIteration):
                if time.monotonic() > end or self.proc.poll() is not None:
                    raise RuntimeError('chromium did not open its DevTools port') from None
                time.sleep(0.2)
        from websockets.sync.client import connect
        self.ws = connect(page['webSocketDebuggerUrl'], max_size=None).__enter__()
        self._id = 0

    def call(self, method: str, **params) -> dict:
        self._id += 1
        self.ws.send(json.dumps({'id': self._id, 'method': method, 'params': params}))
        while True:
            msg = json.loads(self.ws.recv(timeout=60))
            if msg.get('id') == self._id:
                if 'error' in msg:
                    raise RuntimeError(f'{method}: {msg["error"]}')
                return msg['result']

    def screenshot(self) -> np.ndarray:
        png = base64.b64decode(self.call('Page.captureScreenshot', format='png')['data'])
        return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)

    def close(self) -> None:
        self.ws.close()
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        shutil.rmtree(self.profile, ignore_errors=True)


def listeners(ports: list[int]) -> dict[int, set[str]]:
    """The addresses that listen on ``ports`` on this machine (IPv4 and IPv6, /proc/net)."""
    out: dict[int, set[str]] = {p: set() for p in ports}
    for table, v6 in (('/proc/net/tcp', False), ('/proc/net/tcp6', True)):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            addr, port = local.split(':')
            if state != '0A' or int(port, 16) not in out:          # 0A: LISTEN
                continue
            raw = bytes.fromhex(addr)
            if v6:
                words = [raw[i:i + 4][::-1] for i in range(0, 16, 4)]
                text = socket.inet_ntop(socket.AF_INET6, b''.join(words))
            else:
                text = socket.inet_ntoa(raw[::-1])
            out[int(port, 16)].add(text)
    return out


def _longest_run(idx: np.ndarray) -> tuple[int, int] | None:
    if idx.size == 0:
        return None
    run = max(np.split(idx, np.nonzero(np.diff(idx) > 1)[0] + 1), key=len)
    return int(run[0]), int(run[-1])


def image_panel_correlation(shot: np.ndarray, frame: np.ndarray) -> float:
    """r between the drawn image and ``frame``. The image panel is the left column of the
    console's blueprint (operator_console.scene.blueprint); the drawn image is the widest run of
    columns there, and within it the tallest run of rows, that are mostly unlike the panel's
    background (thin UI lines and text are never most of a column)."""
    h, w = shot.shape[:2]
    grey = cv2.cvtColor(shot, cv2.COLOR_BGR2GRAY).astype(np.float64)
    panel = grey[int(0.06 * h):int(0.82 * h), :int(0.6 * w)]
    unlike = np.abs(panel - np.median(panel)) > 12
    cols = _longest_run(np.nonzero(unlike.mean(axis=0) > 0.5)[0])
    if cols is None:
        return 0.0
    rows = _longest_run(np.nonzero(unlike[:, cols[0]:cols[1] + 1].mean(axis=1) > 0.5)[0])
    if rows is None or (rows[1] - rows[0]) < 50 or (cols[1] - cols[0]) < 20:
        return 0.0
    box = panel[rows[0]:rows[1] + 1, cols[0]:cols[1] + 1]
    ref = cv2.resize(frame.astype(np.float64), (box.shape[1], box.shape[0]),
                     interpolation=cv2.INTER_AREA)
    a, b = cv2.GaussianBlur(box, (0, 0), 2.0).ravel(), cv2.GaussianBlur(ref, (0, 0), 2.0).ravel()
    return float(np.corrcoef(a, b)[0, 1])


@pytest.mark.timeout(300)
def test_the_served_web_viewer_draws_the_ultrasound_image(console_episode, start_stack, tmp_path):
    episode = console_episode
    last = None
    with BagReader(episode['bag']) as r:
        for m in r.messages(['/us/image_raw']):
            last = m
    msg = last.message()
    frame = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.step)[:, :msg.width]

    web, grpc = free_tcp_ports(2)
    console = subprocess.Popen(
        [str(Path(sys.executable).parent / 'operator_console'), '--ros-args', '--params-file',
         str(ROOT / 'config' / 'operator_console.yaml'), '-p', 'rerun_web:=true',
         '-p', f'rerun_web_port:={web}', '-p', f'rerun_grpc_port:={grpc}',
         '-p', 'foxglove:=false'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        cwd=tmp_path, env=os.environ.copy())
    chromium = None
    try:
        stack = start_stack('bag_player', '--until', 'bag_player',
                            '-p', f'bag_player:bag:={episode["bag"]}',
                            '-p', 'bag_player:topics:=/us/image_raw,/us/features,/dimc/state,'
                                  '/force/state,/safety/state',
                            '-p', 'bag_player:rate:=2.0',
                            '-p', 'bag_player:wait_for_subscribers:=5')
        assert stack.proc.wait(timeout=200) == 0, stack.log('bag_player')[-2000:]
        listening = listeners([web, grpc])   # the viewer and its data: loopback only
        chromium = Chromium()
        url = f'http://127.0.0.1:{web}/?url=rerun%2Bhttp://127.0.0.1:{grpc}/proxy'
        chromium.call('Page.enable')
        chromium.call('Page.navigate', url=url)
        best, end = 0.0, time.monotonic() + 90.0
        while time.monotonic() < end:         # the viewer loads its wasm, then the data
            time.sleep(3.0)
            shot = chromium.screenshot()
            best = max(best, image_panel_correlation(shot, frame))
            if best >= MIN_CORRELATION:
                break
        if best < MIN_CORRELATION:
            cv2.imwrite(str(tmp_path / 'viewer.png'), shot)      # for the reader; not kept
            pytest.fail(f'image panel r = {best:.2f} after 90 s; the last screenshot is '
                        f'{tmp_path / "viewer.png"}')
    finally:
        if chromium is not None:
            chromium.close()
        console.terminate()
        try:
            out, _ = console.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            console.kill()
            out, _ = console.communicate()
    assert 'serving http://127.0.0.1' in out, out[-2000:]
    assert listening == {web: {'127.0.0.1'}, grpc: {'127.0.0.1'}}, listening
    # The viewer ended with the console: nothing is left holding the ports.
    end = time.monotonic() + 10.0
    while any(listeners([web, grpc]).values()) and time.monotonic() < end:
        time.sleep(0.2)
    assert not any(listeners([web, grpc]).values()), listeners([web, grpc])

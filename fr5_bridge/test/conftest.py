"""Fixtures of the bridge's tests: a port that speaks another protocol, and log lines with their
levels (the node's, or a stand-in logger's for the pure parts)."""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable, Iterator

import pytest


class Talker:
    """A local port that is not the controller's: every connection gets ``payload`` (sent
    ``repeat`` times, ``gap_s`` apart), then is closed. Stands for a wrong port number that
    happens to be open (another service, or the controller's other port)."""

    def __init__(self, payload: bytes, repeat: int = 1, gap_s: float = 0.0) -> None:
        self.payload, self.repeat, self.gap_s = payload, repeat, gap_s
        self.sock = socket.create_server(('127.0.0.1', 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.accepted = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            self.accepted += 1
            threading.Thread(target=self._talk, args=(conn,), daemon=True).start()

    def _talk(self, conn: socket.socket) -> None:
        with conn:
            try:
                for _ in range(self.repeat):
                    conn.sendall(self.payload)
                    if self._stop.wait(self.gap_s):
                        break
            except OSError:
                pass

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        self.sock.close()


@pytest.fixture
def talker() -> Iterator[Callable[..., Talker]]:
    """``talker(payload, repeat=1, gap_s=0.0)`` -> a :class:`Talker`, closed after the test."""
    made: list[Talker] = []

    def start(payload: bytes, repeat: int = 1, gap_s: float = 0.0) -> Talker:
        made.append(Talker(payload, repeat, gap_s))
        return made[-1]

    yield start
    for t in made:
        t.close()


class RecordingLogger:
    """Stands in for the node's rclpy logger and keeps each line as ``(level, text)``; prints
    nothing. (Forwarding to rclpy from here would make this one call site for every caller,
    and rclpy keys a call site's severity and throttle by its line.) ``throttle_duration_sec``
    and the other filters are ignored: every call is kept."""

    def __init__(self, real=None) -> None:
        self.real = real
        self.lines: list[tuple[str, str]] = []
        self._lock = threading.Lock()

    def _keep(self, level: str, text) -> bool:
        with self._lock:
            self.lines.append((level, str(text)))
        return True

    def debug(self, text, **kwargs) -> bool:
        return self._keep('debug', text)

    def info(self, text, **kwargs) -> bool:
        return self._keep('info', text)

    def warn(self, text, **kwargs) -> bool:
        return self._keep('warn', text)

    warning = warn

    def error(self, text, **kwargs) -> bool:
        return self._keep('error', text)

    def fatal(self, text, **kwargs) -> bool:
        return self._keep('fatal', text)

    def __getattr__(self, name: str):
        if self.real is None:
            raise AttributeError(name)
        return getattr(self.real, name)

    def having(self, word: str) -> list[tuple[str, str]]:
        with self._lock:
            return [(level, text) for level, text in self.lines if word in text]


@pytest.fixture
def node_log(monkeypatch) -> RecordingLogger:
    """The bridge node's logger, recorded: patch before the node is built."""
    import rclpy.logging

    from fr5_bridge.node import Fr5BridgeNode

    rec = RecordingLogger(rclpy.logging.get_logger('fr5_bridge'))
    monkeypatch.setattr(Fr5BridgeNode, 'get_logger', lambda self: rec)
    return rec


@pytest.fixture
def log_lines() -> RecordingLogger:
    """A logger for the pure parts (StateLink, the session runner) that keeps each line."""
    return RecordingLogger()

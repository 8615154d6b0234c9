"""Thin socket layers over ``Fr5Controller``: XML-RPC 20003, state push 20004, text port 8080.

Emulates the FR5 controller's network face (reference §1.2-§1.4):
- 20003: XML-RPC over HTTP/1.1 on any path (``/RPC2`` included), keep-alive or one connection
  per call, calls serialized under ``controller.lock``; faults -506 (unknown method) and -502
  (wrong argument count/format). A connection gets ``rpc_idle_timeout_s`` (default
  ``RPC_IDLE_TIMEOUT_S`` = 60 s) to deliver each complete request, the first one counted from
  the connect, the next from the previous reply; past that the server closes it, so a client
  that connects and sends nothing, half a request or a byte at a time frees its handler
  thread. A call being executed (a blocking MoveJ) is never cut, and a request whose body
  ends short of its Content-Length is never executed. Each socket operation also has that
  timeout (a client that never reads its replies). 60 s is far longer than the gaps between
  our clients' calls on one kept-alive connection (8 ms while the bridge servos; in
  ``fr5_payload_identify`` one connection waits out the other's blocking MoveJ, about 3 s at
  its default 20 %, 52 s at 1 %); a client idle for longer (the bridge while held) finds the
  connection closed and ``xmlrpc.client`` reconnects once, transparently (an assumption: the
  real controller's keep-alive behaviour is not documented).
- Every port listens with a backlog of ``LISTEN_BACKLOG`` (128), so a burst of connects waits
  in the kernel instead of being dropped (the stdlib default is 5). A port that cannot be bound
  raises :class:`BindError`, which names the service, host and port.
- 20004: every connected client gets one state frame per ``controller.state_period_ms``, each
  written with a single ``sendall`` (TCP_NODELAY). Each client has its own sender thread and a
  short queue (``STATE_CLIENT_QUEUE`` frames, oldest dropped), so a slow client skips frames
  (its ``frame_cnt`` jumps) instead of blocking anyone; a client that cannot take a frame for
  2 s is dropped. ``frame_cnt`` is one counter
  over all frames produced. Frames are read-only for the client (anything it sends is ignored).
- 8080: the "instant command" text channel ``/f/bIII cnt III id III len III content III/b/f``.
  102 (STOP) stops motion, 689/690 are ServoMoveStart/ServoMoveEnd, 103/104 (PAUSE/RESUME) are
  accepted as no-ops; the reply has the same framing with content "1" on success, "0" otherwise
  (an assumption: only the "1" is documented).

With ``own_clock=True`` a thread calls ``controller.tick(t_ns)`` and ``arm.step(dt_s)`` every
``dt_s`` on absolute deadlines; with ``own_clock=False`` the owner calls ``tick(t_ns, dt_s)``.
Fault injection for client tests lives on ``inject`` (see ``FaultInjector``).
"""

from __future__ import annotations

import contextlib
import logging
import math
import random
import selectors
import socket
import socketserver
import struct
import sys
import threading
import time
import xmlrpc.client
from collections import deque
from typing import Any
from xmlrpc.server import SimpleXMLRPCRequestHandler, SimpleXMLRPCServer

from .arm import ArmBackend
from .controller import Fr5Controller, RpcError
from .state_packet import StatePacker

LOG = logging.getLogger('fr5_emulator')
RPC_IDLE_TIMEOUT_S = 60.0
LISTEN_BACKLOG = 128
STATE_CLIENT_SEND_TIMEOUT_S = 2.0
STATE_CLIENT_QUEUE = 32
_CORRUPTIONS = ('checksum', 'truncate', 'garbage')


class BindError(OSError):
    """One of the emulator's ports could not be bound: names the service, host and port."""

    def __init__(self, service: str, host: str, port: int, cause: OSError) -> None:
        where = f'{host or "*"}:{port}'
        super().__init__(cause.errno, f'{service} port {where}: cannot bind: '
                                      f'{cause.strerror or cause}')
        self.service, self.host, self.port = service, host, port


class FaultInjector:
    """Wire-level faults for client tests. Thread-safe; each call takes effect at once."""

    def __init__(self, emulator: Fr5Emulator) -> None:
        self._emu = emulator
        self._lock = threading.Lock()
        self._corrupt: list[str] = []
        self._stall_until: float | None = None  # monotonic s; inf = until resume
        self.rpc_delay_s = 0.0
        self.rpc_down = False                   # the XML-RPC link cut: connections reset
        self._rng = random.Random(0x5A5A)

    def corrupt_frames(self, n: int = 1, kind: str = 'checksum') -> None:
        """Corrupt the next ``n`` frames: 'checksum' (plausible data, wrong checksum),
        'truncate' (the frame cut short, the next frames normal), or 'garbage' (random bytes,
        never 0x5A, sent just before an intact frame)."""
        if kind not in _CORRUPTIONS:
            raise ValueError(f'kind must be one of {_CORRUPTIONS}')
        with self._lock:
            self._corrupt.extend([kind] * int(n))

    def stall_state(self, seconds: float | None = None) -> None:
        """Stop the 20004 push for ``seconds`` (None: until ``resume_state``); sockets stay open."""
        with self._lock:
            self._stall_until = float('inf') if seconds is None else time.monotonic() + seconds

    def resume_state(self) -> None:
        with self._lock:
            self._stall_until = None

    def rpc_delay(self, seconds: float) -> None:
        """Delay every XML-RPC reply by ``seconds`` (the call still executes first); 0 clears."""
        self.rpc_delay_s = max(0.0, float(seconds))

    def set_rpc_link(self, up: bool) -> None:
        """Cut (False) or restore (True) the XML-RPC link: while cut, open connections are shut
        and every new one is closed unanswered (the client's call fails on the link; a call in
        flight may have executed), as when the cable to the controller is pulled and the
        client's reconnects are reset."""
        self.rpc_down = not up
        if not up and self._emu._rpc is not None:
            self._emu._rpc.close_connections()

    def drop_state_clients(self) -> None:
        """Close every 20004 connection (clients may reconnect)."""
        self._emu._drop_state_clients()

    def _stalled(self) -> bool:
        with self._lock:
            if self._stall_until is None:
                return False
            if time.monotonic() >= self._stall_until:
                self._stall_until = None
                return False
            return True

    def _mangle(self, frame: bytes) -> bytes:
        with self._lock:
            if not self._corrupt:
                return frame
            kind = self._corrupt.pop(0)
        if kind == 'checksum':
            (cs,) = struct.unpack_from('<H', frame, len(frame) - 2)
            return frame[:-2] + struct.pack('<H', (cs + 1) & 0xFFFF)
        if kind == 'truncate':
            return frame[:len(frame) // 2]
        junk = bytes(self._rng.choice([b for b in range(256) if b != 0x5A])
                     for _ in range(self._rng.randint(3, 40)))
        return junk + frame


class _RpcHandler(SimpleXMLRPCRequestHandler):
    protocol_version = 'HTTP/1.1'  # keep-alive; every reply carries Content-Length
    rpc_paths = ()  # accept any path

    def setup(self) -> None:
        self.timeout = self.server.idle_timeout_s  # every socket operation (StreamRequestHandler)
        super().setup()

    def log_message(self, format: str, *args: Any) -> None:
        LOG.debug('xmlrpc %s', format % args)

    def handle_one_request(self) -> None:
        self.server._waiting(self.connection)     # the idle clock runs until the whole request
        super().handle_one_request()

    def do_POST(self) -> None:
        if self.server._emu.inject.rpc_down:    # cut while this connection was open: no reply
            self.close_connection = True
            return
        super().do_POST()

    def decode_request_content(self, data: bytes) -> bytes | None:
        # The body is read (do_POST); a short one ended with the connection (a client gone, or
        # closed as idle): never execute it, though it may parse.
        if len(data) != int(self.headers.get('content-length', -1)):
            self.close_connection = True
            return None
        self.server._executing(self.connection)
        return super().decode_request_content(data)

    def send_response(self, code: int, message: str | None = None) -> None:
        super().send_response(code, message)
        if code >= 500:  # e.g. the body could not be read (a timeout): the stream is unusable
            self.close_connection = True


class _RpcServer(socketserver.ThreadingMixIn, SimpleXMLRPCServer):
    """Threaded XML-RPC server; ``service_actions`` (every poll of ``serve_forever``) closes
    each connection that has waited more than ``idle_timeout_s`` for a complete request."""

    daemon_threads = False  # server_close() joins the handler threads
    block_on_close = True
    allow_reuse_address = True
    request_queue_size = LISTEN_BACKLOG

    def __init__(self, addr: tuple[str, int], emulator: Fr5Emulator,
                 idle_timeout_s: float) -> None:
        self._emu = emulator
        self.idle_timeout_s = idle_timeout_s
        # connection -> monotonic time since it waits for a request; None while one executes
        self._conns: dict[socket.socket, float | None] = {}
        self._conns_lock = threading.Lock()
        super().__init__(addr, requestHandler=_RpcHandler, logRequests=False, allow_none=False,
                         encoding='utf-8')

    def process_request(self, request: Any, client_address: Any) -> None:
        if self._emu.inject.rpc_down:
            self.shutdown_request(request)      # the link is cut (FaultInjector.set_rpc_link)
            return
        with self._conns_lock:
            self._conns[request] = time.monotonic()
        super().process_request(request, client_address)

    def shutdown_request(self, request: Any) -> None:
        with self._conns_lock:
            self._conns.pop(request, None)
        super().shutdown_request(request)

    def _waiting(self, conn: socket.socket) -> None:
        with self._conns_lock:
            if conn in self._conns:
                self._conns[conn] = time.monotonic()

    def _executing(self, conn: socket.socket) -> None:
        with self._conns_lock:
            if conn in self._conns:
                self._conns[conn] = None

    def service_actions(self) -> None:
        super().service_actions()
        now = time.monotonic()
        with self._conns_lock:
            idle = [c for c, since in self._conns.items()
                    if since is not None and now - since > self.idle_timeout_s]
            for c in idle:
                self._conns[c] = math.inf       # closed once; its handler ends on the EOF
        for c in idle:
            LOG.debug('xmlrpc: closing a connection idle for more than %g s', self.idle_timeout_s)
            with contextlib.suppress(OSError):
                c.shutdown(socket.SHUT_RDWR)

    def connection_count(self) -> int:
        with self._conns_lock:
            return len(self._conns)

    def close_connections(self) -> None:
        with self._conns_lock:
            conns = list(self._conns)
        for c in conns:
            with contextlib.suppress(OSError):
                c.shutdown(socket.SHUT_RDWR)

    def handle_error(self, request: Any, client_address: Any) -> None:
        # A client that vanished mid-reply, or a send that timed out, is not the emulator's
        # failure; anything else is logged with its traceback (not printed to stderr).
        if isinstance(sys.exc_info()[1], OSError):
            LOG.debug('xmlrpc: connection from %s ended: %s', client_address, sys.exc_info()[1])
        else:
            LOG.exception('xmlrpc: error serving %s', client_address)

    def _dispatch(self, method: str, params: tuple) -> Any:
        ctl = self._emu.controller
        try:
            with ctl.lock:
                result = ctl.dispatch(method, params)
        except RpcError as exc:
            raise xmlrpc.client.Fault(exc.code, str(exc)) from exc
        delay = self._emu.inject.rpc_delay_s
        if delay > 0.0:
            self._emu._stopping.wait(delay)
        return result


class _StateClient:
    """One 20004 connection: a short frame queue and a sender thread."""

    def __init__(self, sock: socket.socket, emu: Fr5Emulator) -> None:
        self.sock = sock
        self._emu = emu
        self._cond = threading.Condition()
        self._frames: deque[bytes] = deque(maxlen=STATE_CLIENT_QUEUE)
        self.closed = False
        self.frames_sent = 0
        self.thread = threading.Thread(target=self._run, name='fr5-state-client', daemon=True)

    def offer(self, frame: bytes) -> None:
        with self._cond:
            self._frames.append(frame)
            self._cond.notify()

    def close(self) -> None:
        with self._cond:
            if self.closed:
                return
            self.closed = True
            self._cond.notify()
        with contextlib.suppress(OSError):
            self.sock.shutdown(socket.SHUT_RDWR)
        with contextlib.suppress(OSError):
            self.sock.close()

    def _run(self) -> None:
        try:
            while True:
                with self._cond:
                    while not self._frames and not self.closed:
                        self._cond.wait()
                    if self.closed:
                        return
                    frame = self._frames.popleft()
                self.sock.sendall(frame)
                self.frames_sent += 1
        except OSError:
            pass
        finally:
            self.close()
            self._emu._state_client_gone(self)


class Fr5Emulator:
    """The emulated controller on TCP: ``start()`` binds, ``stop()`` closes and joins.

    Port 0 binds an ephemeral port; the bound ports are ``rpc_port``, ``state_port`` and
    ``cmd_port`` after ``start()``. ``arm`` (optional) is stepped by ``tick`` / the own clock.
    """

    def __init__(self, controller: Fr5Controller, arm: ArmBackend | None = None, *,
                 host: str = '127.0.0.1', rpc_port: int = 20003, state_port: int = 20004,
                 cmd_port: int = 8080, own_clock: bool = True, dt_s: float = 0.001,
                 frame_size: int = 1236, rpc_idle_timeout_s: float = RPC_IDLE_TIMEOUT_S) -> None:
        if not rpc_idle_timeout_s > 0.0:
            raise ValueError(f'rpc_idle_timeout_s must be > 0, got {rpc_idle_timeout_s}')
        self.rpc_idle_timeout_s = float(rpc_idle_timeout_s)
        self.controller = controller
        self.arm = arm
        self.host = host
        self.rpc_port, self.state_port, self.cmd_port = rpc_port, state_port, cmd_port
        self.own_clock = own_clock
        self.dt_s = float(dt_s)
        self.packer = StatePacker(frame_size)
        self.inject = FaultInjector(self)
        self.frames_produced = 0
        self._stopping = threading.Event()
        self._threads: list[threading.Thread] = []
        self._rpc: _RpcServer | None = None
        self._state_sock: socket.socket | None = None
        self._cmd_sock: socket.socket | None = None
        self._state_clients: set[_StateClient] = set()
        self._cmd_conns: set[socket.socket] = set()
        self._clients_lock = threading.Lock()
        self._started = False

    # ---------------------------------------------------------------- lifecycle
    def __enter__(self) -> Fr5Emulator:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def start(self) -> None:
        if self._started:
            raise RuntimeError('already started')
        self._stopping.clear()
        try:
            try:
                self._rpc = _RpcServer((self.host, self.rpc_port), self, self.rpc_idle_timeout_s)
            except OSError as exc:
                raise BindError('XML-RPC', self.host, self.rpc_port, exc) from exc
            self.rpc_port = self._rpc.server_address[1]
            self._state_sock = self._listen(self.state_port, 'state push')
            self.state_port = self._state_sock.getsockname()[1]
            self._cmd_sock = self._listen(self.cmd_port, 'text command')
            self.cmd_port = self._cmd_sock.getsockname()[1]
        except OSError:
            self._close_listeners()
            raise
        with self.controller.lock:
            if self.controller.controller_ip == '192.168.58.2' and self.host not in ('', '0.0.0.0'):
                self.controller.controller_ip = self.host
        self._started = True
        self._spawn(lambda: self._rpc.serve_forever(poll_interval=0.05), 'fr5-rpc')
        self._spawn(self._accept_state, 'fr5-state-accept')
        self._spawn(self._push_state, 'fr5-state-push')
        self._spawn(self._accept_cmd, 'fr5-cmd-accept')
        if self.own_clock:
            self._spawn(self._clock, 'fr5-clock')
        LOG.info('FR5 emulator on %s: XML-RPC %d, state %d, text %d', self.host, self.rpc_port,
                 self.state_port, self.cmd_port)

    def stop(self) -> None:
        if not self._started:
            return
        self._started = False
        self._stopping.set()
        self.controller.cancel_blocking_waits()
        if self._rpc is not None:
            self._rpc.shutdown()
            self._rpc.close_connections()
        self._close_listeners()
        self._drop_state_clients()
        with self._clients_lock:
            cmd_conns = list(self._cmd_conns)
        for c in cmd_conns:
            with contextlib.suppress(OSError):
                c.shutdown(socket.SHUT_RDWR)
        for t in self._threads:
            t.join(timeout=2.0)
        self._threads.clear()

    def restart(self, downtime_s: float = 0.2, *, refuse: bool = True) -> None:
        """Emulate a controller reboot: every connection drops, then the controller serves
        again on the same ports in its start-up state (:meth:`Fr5Controller.power_cycle`: F/T
        zero, tools, servo counter lost) with ``frame_cnt`` from 0. With ``refuse`` the ports
        refuse connections for ``downtime_s`` (blocking that long); without, they never stop
        listening (a reboot faster than any reconnect attempt). The arm and its F/T sensor are
        untouched.
        """
        if not self._started:
            raise RuntimeError('not started')
        if not refuse:
            # Connections first, as a real reboot ends them before it serves again: no client
            # ever sees the boot state on a connection it had before.
            if self._rpc is not None:
                self._rpc.close_connections()
            self._drop_state_clients()
            with self.controller.lock:
                self.controller.power_cycle()
                self.packer.frame_cnt = 0
            return
        self.stop()
        self.controller.power_cycle()
        self.packer.frame_cnt = 0
        time.sleep(max(0.0, float(downtime_s)))
        self.start()

    def _spawn(self, target: Any, name: str) -> None:
        t = threading.Thread(target=target, name=name, daemon=True)
        t.start()
        self._threads.append(t)

    def _listen(self, port: int, service: str) -> socket.socket:
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind((self.host, port))
            s.listen(LISTEN_BACKLOG)
        except OSError as exc:
            s.close()
            raise BindError(service, self.host, port, exc) from exc
        s.settimeout(0.05)
        return s

    def _close_listeners(self) -> None:
        if self._rpc is not None:
            self._rpc.server_close()
        for s in (self._state_sock, self._cmd_sock):
            if s is not None:
                with contextlib.suppress(OSError):
                    s.close()

    # ---------------------------------------------------------------- time
    def tick(self, t_ns: int, dt_s: float) -> None:
        """One control step from an external clock: controller tick, then the arm's step."""
        with self.controller.lock:
            self.controller.tick(t_ns)
            if self.arm is not None:
                self.arm.step(dt_s)

    def _clock(self) -> None:
        dt_ns = int(round(self.dt_s * 1e9))
        next_ns = time.monotonic_ns()
        while not self._stopping.is_set():
            now = time.monotonic_ns()
            if now < next_ns:
                self._stopping.wait((next_ns - now) * 1e-9)
                continue
            self.tick(next_ns, self.dt_s)
            next_ns += dt_ns
            if time.monotonic_ns() - next_ns > 50 * dt_ns:  # far behind: drop the backlog
                next_ns = time.monotonic_ns()

    # ---------------------------------------------------------------- 20004
    def _accept_state(self) -> None:
        assert self._state_sock is not None
        while not self._stopping.is_set():
            try:
                conn, _ = self._state_sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            conn.settimeout(STATE_CLIENT_SEND_TIMEOUT_S)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            client = _StateClient(conn, self)
            with self._clients_lock:
                if self._stopping.is_set():
                    client.close()
                    return
                self._state_clients.add(client)
            self.controller.client_connected(3)
            client.thread.start()

    def _state_client_gone(self, client: _StateClient) -> None:
        with self._clients_lock:
            if client not in self._state_clients:
                return
            self._state_clients.discard(client)
        self.controller.client_disconnected(3)

    def _drop_state_clients(self) -> None:
        with self._clients_lock:
            clients = list(self._state_clients)
        for c in clients:
            c.close()
        for c in clients:
            if c.thread.is_alive() and c.thread is not threading.current_thread():
                c.thread.join(timeout=1.0)

    def rpc_connection_count(self) -> int:
        """Open XML-RPC connections (each holds a handler thread)."""
        return 0 if self._rpc is None else self._rpc.connection_count()

    def state_client_count(self) -> int:
        with self._clients_lock:
            return len(self._state_clients)

    def _push_state(self) -> None:
        next_ns = time.monotonic_ns()
        while not self._stopping.is_set():
            period_ns = self.controller.state_period_ms * 1_000_000
            now = time.monotonic_ns()
            if now < next_ns:
                self._stopping.wait(min(next_ns - now, 10_000_000) * 1e-9)
                continue
            next_ns += period_ns
            if now - next_ns > 5 * period_ns:
                next_ns = now + period_ns
            with self._clients_lock:
                clients = list(self._state_clients)
            if not clients or self.inject._stalled():
                continue
            frame = self.inject._mangle(self.packer.pack(self.controller.snapshot()))
            self.frames_produced += 1
            for c in clients:
                c.offer(frame)

    # ---------------------------------------------------------------- 8080
    def _accept_cmd(self) -> None:
        assert self._cmd_sock is not None
        while not self._stopping.is_set():
            try:
                conn, _ = self._cmd_sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with self._clients_lock:
                self._cmd_conns.add(conn)
            self.controller.client_connected(0)
            self._spawn(lambda c=conn: self._serve_cmd(c), 'fr5-cmd-client')

    def _serve_cmd(self, conn: socket.socket) -> None:
        buf = b''
        sel = selectors.DefaultSelector()
        sel.register(conn, selectors.EVENT_READ)
        try:
            while not self._stopping.is_set():
                if not sel.select(timeout=0.1):
                    continue
                chunk = conn.recv(4096)
                if not chunk:
                    return
                buf += chunk
                while True:
                    start = buf.find(b'/f/b')
                    if start < 0:
                        buf = buf[-3:]
                        break
                    end = buf.find(b'/b/f', start + 4)
                    if end < 0:
                        buf = buf[start:]
                        break
                    frame, buf = buf[start:end + 4], buf[end + 4:]
                    reply = self.handle_text_frame(frame)
                    if reply is not None:
                        conn.sendall(reply)
        except OSError:
            pass
        finally:
            sel.close()
            with self._clients_lock:
                self._cmd_conns.discard(conn)
            with contextlib.suppress(OSError):
                conn.close()
            self.controller.client_disconnected(0)

    def handle_text_frame(self, frame: bytes) -> bytes | None:
        """Execute one ``/f/b...III/b/f`` frame and return the reply frame (None if unparsable)."""
        parts = frame.decode('ascii', 'replace').split('III')
        if len(parts) < 6:
            return None
        count, cmd_id = parts[1], parts[2]
        content = 'III'.join(parts[4:-1])
        ctl = self.controller
        with ctl.lock:
            try:
                code = int(cmd_id)
            except ValueError:
                return None
            ctl.record_call(f'text:{code}', (content,))
            if code == 102:
                ok = ctl.StopMotion() == 0
            elif code == 689:
                ok = ctl.ServoMoveStart() == 0
            elif code == 690:
                ok = ctl.ServoMoveEnd() == 0
            else:
                ok = code in (103, 104)
        body = '1' if ok else '0'
        return f'/f/bIII{count}III{cmd_id}III{len(body)}III{body}III/b/f'.encode('ascii')


"""Standard-library clients of the FR5 controller: XML-RPC commands and the 20004 state push.

- :class:`RpcClient`: XML-RPC on port 20003 over one kept-alive HTTP/1.1 connection with a socket
  timeout; calls are serialised by one lock (the controller is a single-writer channel). Errors
  are typed (:mod:`fr5_bridge.errors`, base :class:`~fr5_bridge.errors.ControllerRpcError`):
  :class:`RpcTimeout`, :class:`RpcFault` (XML-RPC faults such as -506 unknown method, -502 bad
  arguments), :class:`RpcCallError` (a non-zero return code), :class:`RpcLinkError` (also a
  reply that does not parse, a fault without an int code, or one over ``MAX_REPLY_BYTES``; a
  port that answers with something other than HTTP, whose first bytes the error shows).
  Nothing else comes out of a reply, whatever its bytes (``benchmarks/fuzz.py --target
  xmlrpc``).
- :class:`StateLink`: a receive-only reader thread on port 20004 that reconnects with the shared
  link monitor's exponential back-off (:mod:`rus_common.link`) and hands every valid frame to a
  callback with its host monotonic receive time. A loss and a failure that repeats are
  warnings, throttled (:class:`~fr5_bridge.report.FailureLog`); the recovery is INFO.

No ROS here; the node composes these with the pure cores.
"""

from __future__ import annotations

import http.client
import logging
import socket
import threading
import time
import xmlrpc.client
from collections.abc import Callable
from typing import Any, NamedTuple

from fr5_bridge.errors import RpcCallError, RpcFault, RpcLinkError, RpcTimeout
from fr5_bridge.protocol import RPC_PORT, STATE_PORT, RobotState, StateFrameParser
from fr5_bridge.report import ERROR, INFO, REMINDER_S, FailureLog, Log, LogLine, StdLog
from rus_common.link import LinkMonitor

__all__ = ['LinkEvent', 'RpcCallError', 'RpcClient', 'RpcFault', 'RpcLinkError', 'RpcTimeout',
           'StateLink']

_log = logging.getLogger(__name__)

# The controller's replies are a few hundred bytes (the largest, a getter of a few dozen
# values, well under 10 kB); more is not a reply to read into memory.
MAX_REPLY_BYTES = 1 << 20
SEEN_BYTES = 24           # of a port's unexpected output, this much is shown in a log line
MAX_ERROR_CHARS = 240     # an error's own text beyond this is cut


def shown(data: bytes) -> str:
    """The start of unexpected bytes for a log line: escaped, at most :data:`SEEN_BYTES`."""
    return repr(bytes(data[:SEEN_BYTES])) + ('...' if len(data) > SEEN_BYTES else '')


def _bounded(text: str) -> str:
    """An exception's text for a log line: printable, at most :data:`MAX_ERROR_CHARS`."""
    if not text.isprintable():
        text = ascii(text)[1:-1]
    return text if len(text) <= MAX_ERROR_CHARS else text[:MAX_ERROR_CHARS] + '...'


class NotHttpReply(http.client.HTTPException):
    """The port answered, but not with HTTP: ``head`` is what its reply began with."""

    def __init__(self, head: bytes) -> None:
        self.head = head
        super().__init__(f'the reply is not HTTP: it began {shown(head)}')


class _Response(http.client.HTTPResponse):
    """Looks at the first bytes before reading a status line: a port that streams something
    else (the state push's binary frames, another service's banner) is told at once, with what
    it sent, not after 64 kB of a 'status line' (or a reset when it closes on our request)."""

    def begin(self) -> None:
        if self.headers is None:
            head = self.fp.peek(SEEN_BYTES)[:SEEN_BYTES]
            if head and not (head.startswith(b'HTTP/') or b'HTTP/'.startswith(head)):
                raise NotHttpReply(head)
        super().begin()


def _refuse_doctype(*args: Any) -> None:
    raise ValueError('a DOCTYPE in an XML-RPC reply')


class _TimeoutTransport(xmlrpc.client.Transport):
    """HTTP/1.1 transport that keeps one connection open and applies a socket timeout.

    ``xmlrpc.client.Transport`` already caches its connection between requests; this adds the
    timeout (applied when the connection is made) and disables Nagle so a small request is not
    held back behind the previous one's ACK. Reading a reply is bounded (:meth:`parse_response`).
    """

    accept_gzip_encoding = False     # the controller never compresses; do not invite it

    def __init__(self, timeout_s: float) -> None:
        super().__init__()
        self.timeout_s = timeout_s

    def make_connection(self, host: Any) -> http.client.HTTPConnection:
        conn = super().make_connection(host)
        conn.timeout = self.timeout_s
        conn.response_class = _Response
        if conn.sock is None:
            conn.connect()
            conn.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return conn

    def getparser(self) -> tuple[Any, xmlrpc.client.Unmarshaller]:
        """The stdlib's expat parser, refusing any DOCTYPE: XML-RPC has none, and a DTD's
        entities can expand a small reply into megabytes (expat's own amplification guard
        lets about 8 MB through)."""
        parser, unmarshaller = super().getparser()
        expat = getattr(parser, '_parser', None)
        if expat is not None:
            expat.StartDoctypeDeclHandler = _refuse_doctype
        return parser, unmarshaller

    def parse_response(self, response: http.client.HTTPResponse) -> tuple:
        """The reply's values, as ``xmlrpc.client.Transport.parse_response`` reads them, but
        bounded and with one error type: a body over :data:`MAX_REPLY_BYTES` or a compressed one
        and anything the XML parser or the unmarshaller refuses (expat's ``ExpatError``, and the
        ``ValueError``, ``TypeError``, ``IndexError`` of a wrong value, a broken struct or a
        fault without its members) raise ``xmlrpc.client.ResponseError``; a body still arriving
        ``timeout_s`` after the headers (a trickle that never trips the socket timeout) raises
        ``TimeoutError``. A well-formed fault stays an ``xmlrpc.client.Fault``."""
        if response.getheader('Content-Encoding', ''):
            raise xmlrpc.client.ResponseError(
                f"reply with Content-Encoding {response.getheader('Content-Encoding')!r:.40}")
        parser, unmarshaller = self.getparser()
        size = 0
        deadline = time.monotonic() + self.timeout_s
        try:
            while data := response.read(1024):
                size += len(data)
                if size > MAX_REPLY_BYTES:
                    raise xmlrpc.client.ResponseError(f'reply over {MAX_REPLY_BYTES} bytes')
                if time.monotonic() > deadline:
                    raise TimeoutError(f'reply still arriving after {self.timeout_s:g} s')
                parser.feed(data)
            parser.close()
            return unmarshaller.close()
        except (xmlrpc.client.Fault, xmlrpc.client.ResponseError, OSError,
                http.client.HTTPException):
            raise
        except Exception as exc:  # the parser and unmarshaller raise many types on bad input
            raise xmlrpc.client.ResponseError(
                f'malformed reply: {type(exc).__name__}: {exc!s:.200}') from None


class RpcClient:
    """XML-RPC client of the controller's port 20003 (``http://host:port`` POSTs to ``/RPC2``).

    Every call holds one lock, so calls from several threads are serialised. After a timeout or
    a broken connection the connection is closed, so a late reply can never be read as the
    answer to the next call; the next call reconnects.
    """

    def __init__(self, host: str, port: int, timeout_s: float) -> None:
        if not timeout_s > 0.0:
            raise ValueError(f'timeout_s must be > 0, got {timeout_s}')
        self.host, self.port, self.timeout_s = host, port, timeout_s
        self._transport = _TimeoutTransport(timeout_s)
        self._proxy = xmlrpc.client.ServerProxy(f'http://{host}:{port}',
                                                transport=self._transport, allow_none=False)
        self._lock = threading.Lock()
        self.calls = 0
        self.timeouts = 0
        self.failures = 0
        self.last_call_s = 0.0       # duration of the latest completed call

    def call(self, method: str, *params: Any) -> Any:
        """The raw result of ``method(*params)``; raises a subclass of
        :class:`~fr5_bridge.errors.ControllerRpcError`."""
        with self._lock:
            self.calls += 1
            t0 = time.perf_counter()
            try:
                result = getattr(self._proxy, method)(*params)
            except xmlrpc.client.Fault as exc:
                self.failures += 1
                code = exc.faultCode
                if isinstance(code, bool) or not isinstance(code, int):
                    self._transport.close()
                    raise RpcLinkError(method, 'malformed fault: a faultCode of type '
                                       f'{type(code).__name__}') from None
                text = exc.faultString     # str() of a deeply nested value recurses
                raise RpcFault(method, code, text if isinstance(text, str)
                               else f'(a faultString of type {type(text).__name__})') from None
            except TimeoutError:
                self.timeouts += 1
                self._transport.close()
                raise RpcTimeout(method, self.timeout_s) from None
            except NotHttpReply as exc:
                self.failures += 1
                self._transport.close()
                raise RpcLinkError(method, f'{exc}: is port {self.port} the controller XML-RPC '
                                   f'port (rpc_port, normally {RPC_PORT})?') from None
            except (OSError, http.client.HTTPException, xmlrpc.client.ProtocolError,
                    xmlrpc.client.ResponseError) as exc:
                self.failures += 1
                self._transport.close()
                raise RpcLinkError(method, _bounded(f'{type(exc).__name__}: {exc}'),
                                   refused=isinstance(exc, ConnectionRefusedError)) from None
            self.last_call_s = time.perf_counter() - t0
            return result

    def command(self, method: str, *params: Any) -> None:
        """A setter or motion call: the reply is a bare int error code, 0 = OK."""
        result = self.call(method, *params)
        code = result[0] if isinstance(result, (list, tuple)) and result else result
        if isinstance(code, bool) or not isinstance(code, int):
            raise RpcCallError(method, -1)
        if code != 0:
            raise RpcCallError(method, code)

    def get(self, method: str, *params: Any) -> list[Any]:
        """A getter: the reply is ``[err, v1, v2, ...]``; returns ``[v1, v2, ...]`` when err = 0.

        A bare int reply (some firmware answers an error that way) is an error code.
        """
        result = self.call(method, *params)
        if isinstance(result, (list, tuple)) and result and isinstance(result[0], int) \
                and not isinstance(result[0], bool):
            if result[0] != 0:
                raise RpcCallError(method, int(result[0]))
            return list(result[1:])
        if isinstance(result, int) and not isinstance(result, bool):
            raise RpcCallError(method, result if result != 0 else -1)
        raise RpcCallError(method, -1)

    def close(self) -> None:
        with self._lock:
            self._transport.close()


class LinkEvent(NamedTuple):
    """A change of the state link, for the session: a session began (``up``), ended, or a
    connect attempt failed (``refused``: nothing listens on the port)."""

    t_ns: int
    up: bool
    refused: bool = False


class StateLink:
    """Receive-only reader of the 20004 state push, in its own thread.

    Connects, shuts its write side (the client never sends on this port), feeds every received
    chunk to a :class:`StateFrameParser` and calls ``on_state(state, t_recv_ns)`` for each valid
    frame, ``t_recv_ns`` being ``time.monotonic_ns()`` right after ``recv`` returned. A refused
    connection, EOF, error or ``stall_reconnect_s`` without a valid frame closes the socket; the
    retries and their back-off (``backoff_min_s`` doubling to ``backoff_max_s``, back to the
    minimum once a connection has delivered a valid frame) are the shared
    :class:`rus_common.link.LinkMonitor`'s. ``on_link(LinkEvent)`` gets every session start and
    end and every failed connect. Exceptions raised by the callbacks are counted and logged
    (ERROR), never allowed to end the thread.

    The log (``log``: info/warn/error, an rclpy logger; default this module's logger): the
    first connect and the first frame at INFO; a link that streamed and ended (a stall, EOF,
    an error) at WARN; connects that fail and connections that bring no valid frame (a wrong
    port that is open: what it sent is shown) at WARN, throttled by a
    :class:`~fr5_bridge.report.FailureLog`: one line per change, then a reminder every
    ``reminder_s`` with the time and the attempts so far; the recovery at INFO with the outage.
    """

    def __init__(self, host: str, port: int,
                 on_state: Callable[[RobotState, int], None], *,
                 connect_timeout_s: float = 0.5, stall_reconnect_s: float = 1.0,
                 backoff_min_s: float = 0.1, backoff_max_s: float = 2.0,
                 log: Log | None = None, reminder_s: float = REMINDER_S,
                 on_link: Callable[[LinkEvent], None] | None = None,
                 recv_bytes: int = 65536) -> None:
        self.host, self.port = host, port
        self._on_state = on_state
        self.log = log or StdLog(_log)
        self._on_link = on_link or (lambda event: None)
        self.connect_timeout_s = connect_timeout_s
        self.stall_reconnect_s = stall_reconnect_s
        self.monitor = LinkMonitor(stall_reconnect_s, backoff_min_s, backoff_max_s)
        self._what = f'state link {host}:{port}'
        self.failures = FailureLog(self._what, reminder_s)
        self._recv_bytes = recv_bytes
        self.parser = StateFrameParser()
        self.bytes_received = 0
        self.callback_errors = 0
        self.last_state: RobotState | None = None
        self.last_recv_ns: int | None = None      # monotonic receive time of the newest valid frame
        self._session_bytes = 0                    # of the connection being read
        self._session_frames = 0
        self._session_head = b''
        self._session_bad = 0                      # bad frames before it began
        self._stop = threading.Event()
        self._sock: socket.socket | None = None
        self._sock_lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name='fr5_state_link', daemon=True)

    # ------------------------------------------------------------------ public
    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        self._close_socket()
        if self._thread.is_alive():
            self._thread.join(timeout_s)

    def age_s(self, now_ns: int) -> float:
        """Seconds since the newest valid frame arrived (inf before the first)."""
        if self.last_recv_ns is None:
            return float('inf')
        return max(0.0, (now_ns - self.last_recv_ns) * 1e-9)

    @property
    def connected(self) -> bool:
        """The socket is connected (valid frames may or may not be flowing)."""
        return self.monitor.is_open

    @property
    def connects(self) -> int:
        return self.monitor.opens

    @property
    def disconnects(self) -> int:
        return self.monitor.disconnects

    @property
    def connect_failures(self) -> int:
        return self.monitor.open_failures

    @property
    def bad_frames(self) -> int:
        return self.parser.counters.bad_frames

    # ------------------------------------------------------------------ thread
    def _close_socket(self) -> None:
        with self._sock_lock:
            sock, self._sock = self._sock, None
        if sock is not None:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            sock.close()

    def _callback(self, fn: Callable, *args: Any) -> None:
        try:
            fn(*args)
        except Exception as exc:  # contain callback bugs: the link must keep reading
            self.callback_errors += 1
            if self.callback_errors == 1 or self.callback_errors % 1000 == 0:
                self._say(LogLine(ERROR, f'{self._what}: callback raised '
                                  f'{type(exc).__name__}: {exc} ({self.callback_errors} so far)'))

    def _say(self, line: LogLine | None) -> None:
        if line is None:
            return
        try:
            getattr(self.log, line.level)(line.text)
        except Exception:  # a logger that fails (shutting down) must not end the thread
            _log.error(line.text)

    def _connect_failed(self, exc: OSError) -> str:
        retry = f'retrying every <= {self.monitor.backoff.max_ns * 1e-9:g} s'
        if isinstance(exc, ConnectionRefusedError):
            return (f'connect refused ({exc}): nothing listens there; the controller software '
                    f'is not up, or state_port is wrong (the state push is on {STATE_PORT}); '
                    f'{retry}')
        if isinstance(exc, TimeoutError):
            return (f'connect timed out after {self.connect_timeout_s:g} s: is the arm powered '
                    f'and on this network? {retry}')
        return f'connect failed ({_bounded(str(exc))}); {retry}'

    def _ended(self, t_ns: int, end: str, why: str) -> LogLine | None:
        """The log line for a connection that ended at ``t_ns`` (its ``end``, ``why``)."""
        if self._session_frames:
            return self.failures.failed(t_ns, 'lost', f'link lost: {why}; reconnecting',
                                        attempt=False)
        n = self._session_bytes
        bad = self.parser.counters.bad_frames - self._session_bad
        seen = 'nothing received' if n == 0 else (
            f'{n} bytes received, beginning {shown(self._session_head)}'
            + (f', {bad} bad frames' if bad else ''))
        ended = {'closed': 'the peer closed the connection',
                 'stall': f'no data for {self.stall_reconnect_s:g} s',
                 'no_frame': f'in {self.stall_reconnect_s:g} s of data'}.get(end, why)
        return self.failures.failed(
            t_ns, 'no_frames', f'connected, but no valid state frame ({ended}; {seen}): is port '
            f'{self.port} the controller state push (state_port, normally {STATE_PORT})?')

    def _run(self) -> None:
        mon = self.monitor
        while not self._stop.is_set():
            now = time.monotonic_ns()
            if not mon.should_open(now):
                self._stop.wait(mon.backoff.wait_s(now))
                continue
            try:
                sock = socket.create_connection((self.host, self.port),
                                                timeout=self.connect_timeout_s)
            except OSError as exc:
                mon.open_failed(now, str(exc))
                self._say(self.failures.failed(
                    now, ('connect', type(exc).__name__, exc.errno), self._connect_failed(exc)))
                self._callback(self._on_link, LinkEvent(
                    now, False, isinstance(exc, ConnectionRefusedError)))
                continue
            with self._sock_lock:
                if self._stop.is_set():
                    sock.close()
                    return
                self._sock = sock
            end, why = self._serve(sock)
            self._close_socket()
            t_ns = time.monotonic_ns()
            mon.lost(t_ns, why)
            if not self._stop.is_set():
                self._say(self._ended(t_ns, end, why))
                self._callback(self._on_link, LinkEvent(t_ns, False))

    def _serve(self, sock: socket.socket) -> tuple[str, str]:
        """Read one connection until it ends; returns how it ended (closed, stall, no_frame,
        error, stopped) and why, in words."""
        try:
            sock.shutdown(socket.SHUT_WR)
        except OSError:
            pass
        sock.settimeout(self.stall_reconnect_s)
        self.parser.reset()
        self._session_bytes = self._session_frames = 0
        self._session_head = b''
        self._session_bad = self.parser.counters.bad_frames
        mon = self.monitor
        t_ns = time.monotonic_ns()
        mon.opened(t_ns)
        if not self.failures.failing:
            self._say(LogLine(INFO, f'{self._what}: connected, waiting for state frames'))
        self._callback(self._on_link, LinkEvent(t_ns, True))
        while not self._stop.is_set():
            try:
                data = sock.recv(self._recv_bytes)
            except TimeoutError:
                return 'stall', f'no data for {self.stall_reconnect_s:g} s'
            except OSError as exc:
                return 'error', f'receive failed ({_bounded(str(exc))})'
            t_recv_ns = time.monotonic_ns()
            if not data:
                return 'closed', 'closed by the controller'
            self.bytes_received += len(data)
            if len(self._session_head) < SEEN_BYTES:
                self._session_head += data[:SEEN_BYTES - len(self._session_head)]
            self._session_bytes += len(data)
            for state in self.parser.feed(data):
                self.last_state = state
                self.last_recv_ns = t_recv_ns
                self._session_frames += 1
                line = mon.data(t_recv_ns)
                if self._session_frames == 1:
                    outage = self.failures.recovered(t_recv_ns)
                    if line or outage:
                        self._say(LogLine(INFO, f'{self._what}: {line or "streaming"}'
                                          + (f' ({outage})' if outage else '')))
                self._callback(self._on_state, state, t_recv_ns)
            if mon.timed_out(t_recv_ns):
                return 'no_frame', f'no valid frame for {self.stall_reconnect_s:g} s'
        return 'stopped', 'stopped'

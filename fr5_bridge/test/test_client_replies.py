"""RpcClient against hostile replies over a real socket: whatever the controller sends, only the
bridge's own error types come out, fast and without reading megabytes (regressions found by
``benchmarks/fuzz.py --target xmlrpc``)."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator

import pytest

from fr5_bridge.client import (
    MAX_REPLY_BYTES,
    RpcCallError,
    RpcClient,
    RpcFault,
    RpcLinkError,
    RpcTimeout,
)

HEAD = '<?xml version="1.0"?><methodResponse>'


def _xml(inner: str) -> bytes:
    return (HEAD + inner + '</methodResponse>').encode()


def _http(body: bytes) -> bytes:
    return b'HTTP/1.1 200 OK\r\nContent-Type: text/xml\r\nContent-Length: %d\r\n\r\n' \
        % len(body) + body


class Server:
    """Answers every request on a local port with ``reply`` (bytes, or a list of pieces sent
    ``gap_s`` apart)."""

    def __init__(self) -> None:
        self.sock = socket.create_server(('127.0.0.1', 0))
        self.port = self.sock.getsockname()[1]
        self.reply: bytes | list[bytes] = b''
        self.gap_s = 0.0
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        self.sock.settimeout(0.1)
        while not self._stop:
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            with conn:
                try:
                    request = b''
                    while b'</methodCall>' not in request:     # the whole request
                        chunk = conn.recv(65536)
                        if not chunk:
                            break
                        request += chunk
                    pieces = self.reply if isinstance(self.reply, list) else [self.reply]
                    for piece in pieces:
                        conn.sendall(piece)
                        time.sleep(self.gap_s)
                except OSError:
                    pass

    def close(self) -> None:
        self._stop = True
        self._thread.join(2.0)
        self.sock.close()


@pytest.fixture
def server() -> Iterator[Server]:
    s = Server()
    yield s
    s.close()


@pytest.mark.parametrize('body', [
    b'<?xml version="1.0"?><methodResponse><params>',                       # truncated XML
    b'not xml at all',
    _xml('<params><param><value><int>abc</int></value></param></params>'),   # wrong value
    _xml('<params><param><value><boolean>2</boolean></value></param></params>'),
    _xml('<params><param><value><struct><member><value><int>1</int></value></member>'
         '</struct></value></param></params>'),                              # member, no name
    _xml('<fault><value><int>3</int></value></fault>'),                     # fault, no struct
    _xml('<fault><value><struct><member><name>faultCode</name><value><string>x</string>'
         '</value></member><member><name>faultString</name><value><string>y</string></value>'
         '</member></struct></value></fault>'),                              # string faultCode
])
def test_a_malformed_reply_is_a_link_error(server: Server, body: bytes) -> None:
    server.reply = _http(body)
    rpc = RpcClient('127.0.0.1', server.port, 1.0)
    with pytest.raises(RpcLinkError):
        rpc.call('GetActualTCPPose', 0)
    rpc.close()


def test_a_fault_with_a_deeply_nested_string_is_a_fault(server: Server) -> None:
    nested = '<array><data><value>' * 3000 + '<int>0</int>' + '</value></data></array>' * 3000
    server.reply = _http(_xml('<fault><value><struct><member><name>faultCode</name><value>'
                              '<int>-502</int></value></member><member><name>faultString'
                              f'</name><value>{nested}</value></member></struct></value>'
                              '</fault>'))
    rpc = RpcClient('127.0.0.1', server.port, 1.0)
    with pytest.raises(RpcFault) as err:           # RecursionError from str() before
        rpc.call('GetActualTCPPose', 0)
    assert err.value.code == -502


def test_an_entity_bomb_is_refused_before_it_expands(server: Server) -> None:
    ents = '<!ENTITY e0 "lol">' + ''.join(f'<!ENTITY e{i} "{f"&e{i - 1};" * 10}">'
                                          for i in range(1, 9))
    server.reply = _http((f'<?xml version="1.0"?><!DOCTYPE m [{ents}]><methodResponse><params>'
                          '<param><value><string>&e8;</string></value></param></params>'
                          '</methodResponse>').encode())
    rpc = RpcClient('127.0.0.1', server.port, 1.0)
    t0 = time.monotonic()
    with pytest.raises(RpcLinkError, match='DOCTYPE'):
        rpc.call('GetActualTCPPose', 0)
    assert time.monotonic() - t0 < 0.5


def test_a_reply_over_the_cap_is_not_read_into_memory(server: Server) -> None:
    server.reply = _http(_xml('<params><param><value><string>' + 'x' * MAX_REPLY_BYTES
                              + '</string></value></param></params>'))
    rpc = RpcClient('127.0.0.1', server.port, 1.0)
    with pytest.raises(RpcLinkError, match='over'):
        rpc.call('GetActualTCPPose', 0)


def test_a_trickled_reply_times_out_in_bounded_time(server: Server) -> None:
    body = _xml('<params><param><value><string>' + 'x' * 20000
                + '</string></value></param></params>')
    reply = _http(body)
    server.reply = [reply[:200]] + [reply[i:i + 1024] for i in range(200, len(reply), 1024)]
    server.gap_s = 0.05                  # each piece well inside the socket timeout
    rpc = RpcClient('127.0.0.1', server.port, 0.3)
    t0 = time.monotonic()
    with pytest.raises(RpcTimeout):
        rpc.call('GetActualTCPPose', 0)
    assert time.monotonic() - t0 < 0.8


def test_a_boolean_error_code_is_not_an_ok(server: Server) -> None:
    server.reply = _http(_xml('<params><param><value><array><data><value><boolean>0</boolean>'
                              '</value><value><double>1.5</double></value></data></array>'
                              '</value></param></params>'))
    rpc = RpcClient('127.0.0.1', server.port, 1.0)
    with pytest.raises(RpcCallError):
        rpc.get('GetActualTCPPose', 0)

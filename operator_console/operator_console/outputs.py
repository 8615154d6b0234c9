"""Where the console's rerun recording goes: a file, the served web viewer, the native viewer.

The web viewer and the native viewer are the ``rerun`` program of the rerun-sdk wheel, started
as a child process with ``--bind rerun_host``: the SDK's own ``serve_web_viewer`` and ``spawn``
have no bind address and listen on every interface, where the console binds loopback unless
told otherwise. The recording streams to them over gRPC (``rr.GrpcSink``).
"""

from __future__ import annotations

import ctypes
import signal
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import rerun as rr

from operator_console.params import OperatorConsoleParams
from operator_console.scene import blueprint


def _die_with_parent() -> None:
    """In the child, before exec: SIGTERM when the console dies, even by SIGKILL (Linux
    PR_SET_PDEATHSIG), so no viewer is left holding the ports."""
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)


def _start(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen([rerun_program(), *args], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            preexec_fn=_die_with_parent)


def rerun_program() -> str:
    """The viewer binary of the rerun-sdk wheel (``rerun_cli/rerun``). Not the ``rerun`` script
    on PATH: that is a Python wrapper that runs the binary as its own child, which would outlive
    a terminated wrapper holding the ports."""
    import rerun_cli
    binary = Path(rerun_cli.__file__).parent / 'rerun'
    if not binary.exists():
        raise FileNotFoundError(f'the rerun viewer binary of rerun-sdk is missing: {binary}')
    return str(binary)


@dataclass
class Outputs:
    """The open recording, the URLs it is served on, and the viewer processes it started."""

    rec: rr.RecordingStream
    urls: list[str] = field(default_factory=list)
    children: list[subprocess.Popen] = field(default_factory=list)

    def close(self) -> None:
        for child in self.children:
            child.terminate()
        for child in self.children:
            try:
                child.wait(timeout=5)
            except subprocess.TimeoutExpired:
                child.kill()


def open_recording(params: OperatorConsoleParams) -> Outputs:
    """The rerun stream with the sinks the parameters ask for."""
    # With no rerun output asked for (Foxglove only), the stream drops what it is given rather
    # than buffering it in memory for a viewer that never comes.
    out = Outputs(rr.RecordingStream(params.recording_name,
                                     default_enabled=params.rerun_outputs))
    # A viewer reaches a server bound to every interface on this host's loopback.
    host = '127.0.0.1' if params.rerun_host in ('0.0.0.0', '::') else params.rerun_host
    sinks: list = []
    if params.rrd_path:
        sinks.append(rr.FileSink(params.rrd_path))
    if params.rerun_web:
        out.children.append(_start(
            ['--serve-web', '--bind', params.rerun_host, '--web-viewer-port',
             str(params.rerun_web_port), '--port', str(params.rerun_grpc_port),
             '--server-memory-limit', '1GiB']))
        grpc_url = f'rerun+http://{host}:{params.rerun_grpc_port}/proxy'
        sinks.append(rr.GrpcSink(grpc_url))
        out.urls.append(f'http://{host}:{params.rerun_web_port}/?url={grpc_url}')
    if params.rerun_spawn:
        port = params.rerun_grpc_port + 1
        out.children.append(_start(['--bind', params.rerun_host, '--port', str(port)]))
        sinks.append(rr.GrpcSink(f'rerun+http://{host}:{port}/proxy'))
    if sinks:
        out.rec.set_sinks(*sinks, default_blueprint=blueprint())
    return out

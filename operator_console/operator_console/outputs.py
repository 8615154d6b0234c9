"""Where the console's rerun recording goes: a file, the served web viewer, the native viewer."""

from __future__ import annotations

import rerun as rr

from operator_console.params import OperatorConsoleParams
from operator_console.scene import blueprint


def open_recording(params: OperatorConsoleParams) -> tuple[rr.RecordingStream, list[str]]:
    """The rerun stream with the sinks the parameters ask for; the URLs it serves."""
    wanted = params.rerun_outputs
    # With no rerun output asked for (Foxglove only), the stream drops what it is given rather
    # than buffering it in memory for a viewer that never comes.
    rec = rr.RecordingStream(params.recording_name, default_enabled=wanted)
    sinks: list = []
    urls: list[str] = []
    if params.rrd_path:
        sinks.append(rr.FileSink(params.rrd_path))
    if params.rerun_web:
        sinks.append(rr.GrpcServerSink(bind_ip=params.rerun_host, port=params.rerun_grpc_port))
    if sinks:
        rec.set_sinks(*sinks, default_blueprint=blueprint())
    if params.rerun_web:
        # A viewer reaches a server bound to every interface on this host's loopback.
        host = '127.0.0.1' if params.rerun_host in ('0.0.0.0', '::') else params.rerun_host
        grpc_url = f'rerun+http://{host}:{params.rerun_grpc_port}/proxy'
        rr.serve_web_viewer(web_port=params.rerun_web_port, open_browser=False,
                            connect_to=grpc_url)
        urls.append(f'http://{host}:{params.rerun_web_port}/?url={grpc_url}')
    if params.rerun_spawn:
        # spawn() replaces the sinks, so the viewer is added after them by connecting to it.
        rr.spawn(connect=False, port=params.rerun_grpc_port + 1)
        rec.set_sinks(*sinks, rr.GrpcSink(f'rerun+http://127.0.0.1:'
                                          f'{params.rerun_grpc_port + 1}/proxy'),
                      default_blueprint=blueprint())
    return rec, urls

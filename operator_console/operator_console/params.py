"""The console's parameter schema (config/operator_console.yaml)."""

from __future__ import annotations

from dataclasses import dataclass

from rus_common.schema import ParameterValueError, param, validate


@dataclass(frozen=True)
class OperatorConsoleParams:
    rerun_spawn: bool = param(False, 'Start the native rerun viewer and stream to it',
                              read_only=True)
    rerun_web: bool = param(False, 'Serve the rerun web viewer on this host', read_only=True)
    rerun_host: str = param('127.0.0.1', 'Address the web viewer and its data server bind '
                                         '(loopback unless told otherwise)', read_only=True)
    rerun_web_port: int = param(9090, 'HTTP port of the web viewer', minimum=1, maximum=65535,
                                read_only=True)
    rerun_grpc_port: int = param(9876, 'gRPC port the web viewer reads the data from',
                                 minimum=1, maximum=65535, read_only=True)
    rrd_path: str = param('', "Write the session to this .rrd file ('' for none)", read_only=True)
    foxglove: bool = param(False, 'Serve the topics to Foxglove over its WebSocket protocol',
                           read_only=True)
    foxglove_host: str = param('127.0.0.1', 'Address the Foxglove server binds (loopback '
                                            'unless told otherwise)', read_only=True)
    foxglove_port: int = param(8765, 'Port of the Foxglove server (0: any free port)',
                               minimum=0, maximum=65535, read_only=True)
    allow_actions: bool = param(False, "Offer the operator's actions (enable, stop, tare, F*) "
                                       'on the Foxglove server', read_only=True)
    action_timeout_s: float = param(5.0, 'How long an action waits for its service', unit='s',
                                    minimum=0.1, maximum=60.0, read_only=True)
    recording_name: str = param('operator_console', 'rerun application id', read_only=True)

    @property
    def rerun_outputs(self) -> bool:
        return bool(self.rerun_spawn or self.rerun_web or self.rrd_path)

    def __post_init__(self) -> None:
        validate(self)
        if not (self.rerun_spawn or self.rerun_web or self.rrd_path or self.foxglove):
            raise ParameterValueError('rerun_web', 'rerun_spawn, rerun_web, rrd_path and '
                                      'foxglove are all off: the console would show nothing')
        if self.allow_actions and not self.foxglove:
            raise ParameterValueError('allow_actions', 'the actions are offered on the '
                                                      'Foxglove server: set foxglove true too')

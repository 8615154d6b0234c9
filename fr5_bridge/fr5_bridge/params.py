"""Parameter schema of the FR5 bridge. Everything that moves the arm is read-only at run time.

Step caps: the supervisor clamps ``safety/cmd_twist`` to 10 mm/s and 5 deg/s; at the 8 ms servo
period that is 0.08 mm and 0.04 deg per step, the defaults here. A step is capped at the hard
speed limits the supervisor reads too (:mod:`rus_common.safety_limits`: 20 mm/s, 15 deg/s)
whatever the servo period, so this file can make the bridge stricter than the supervisor, never
laxer.

The controller address (``host``) is checked in two steps: its form here, in the schema (an IP
address of one host, or a host name by RFC 1123), and, at start-up, that it resolves
(:func:`controller_host`). A mistyped address or a name that resolves nowhere is a
configuration error naming the parameter; a valid address where nothing answers is not (the
arm may be powered later): the bridge retries it.
"""

from __future__ import annotations

import dataclasses
import ipaddress
import re
import socket
from collections.abc import Callable
from dataclasses import dataclass

from fr5_bridge.protocol import DEFAULT_ARM_HOST, RPC_PORT, SIM_HOST, STATE_PORT
from fr5_bridge.servo import ServoLimits
from fr5_bridge.session import SessionConfig
from rus_common.payload import PayloadParams
from rus_common.safety_limits import HARD_MAX_ANGULAR_SPEED_DEG_S, HARD_MAX_LINEAR_SPEED_MM_S
from rus_common.schema import ConfigError, ParameterValueError, describe, param, validate

BACKEND_HOSTS = {'sim': SIM_HOST, 'fr5': DEFAULT_ARM_HOST}
HARD_MAX_CMD_TIMEOUT_S = 0.2
HARD_MAX_STATE_TIMEOUT_S = 0.5
# The probe TCP of the simulated probe: its face 185 mm along flange z, axes = flange axes.
DEFAULT_TOOL_COORD = (0.0, 0.0, 185.0, 0.0, 0.0, 0.0)
_HOST_LABEL = re.compile(r'[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?')
_SCOPE_ID = re.compile(r'[A-Za-z0-9_.-]{1,15}')       # an interface name or index (IFNAMSIZ)


def _address(host: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address | None:
    try:
        return ipaddress.ip_address(host)
    except ValueError:
        return None


def host_problem(host: str) -> str:
    """Why ``host`` cannot be the controller's address, '' if it can.

    An address: IPv4 in dotted-quad form (``192.168.58.2``) or IPv6 (``fe80::1%eth0``), of one
    host (not 0.0.0.0, ``::``, a broadcast or multicast address). A name: RFC 1123 labels
    (letters, digits, inner hyphens, 1-63 characters each, 253 in all, an optional final dot),
    the last label not all digits, so that a mistyped address (``192.168.58.999``, ``127.1``)
    is refused rather than looked up as a name. No port, scheme, path, space or brackets.
    """
    addr = _address(host)
    if addr is not None:
        if addr.is_unspecified or addr.is_multicast or (
                addr.version == 4 and addr == ipaddress.IPv4Address('255.255.255.255')):
            return f'{describe(host)} is not the address of one host'
        scope = getattr(addr, 'scope_id', None)
        if scope is not None and not _SCOPE_ID.fullmatch(scope):
            return f'{describe(host)}: {describe(scope)} is not an interface name'
        return ''
    name = host[:-1] if host.endswith('.') else host
    labels = name.split('.')
    if not name or len(name) > 253 or not all(_HOST_LABEL.fullmatch(x) for x in labels):
        return (f'{describe(host)} is neither an IP address (e.g. 192.168.58.2) nor a host '
                'name (letters, digits, hyphens and dots; no port, scheme or spaces)')
    if labels[-1].isdigit():
        return (f'{describe(host)} is not an IP address: four numbers 0-255 separated by dots, '
                'e.g. 192.168.58.2')
    return ''


def controller_host(p: BridgeParams,
                    getaddrinfo: Callable[..., list] | None = None) -> str:
    """The controller address the clients connect to (``p.resolved_host``), once it is known
    to resolve; raises :class:`ConfigError` naming ``host`` if it does not.

    An IP address is checked by the resolver without a DNS query (``AI_NUMERICHOST``: an IPv6
    scope must name an interface of this machine); a name is looked up once (which may take the
    resolver's timeout when no DNS server answers). The clients connect by the name, so a
    changed DNS entry is followed. ``getaddrinfo`` (default :func:`socket.getaddrinfo`) is for
    tests.
    """
    resolve = getaddrinfo or socket.getaddrinfo
    host = p.resolved_host
    flags = socket.AI_NUMERICHOST if _address(host) is not None else 0
    try:
        found = resolve(host, p.rpc_port, type=socket.SOCK_STREAM, flags=flags)
    except (OSError, UnicodeError) as exc:       # socket.gaierror is an OSError
        raise ConfigError(f"parameter 'host': {describe(host)} does not resolve ({exc}); give "
                          "the controller's IP address (the FR5 default is "
                          f'{DEFAULT_ARM_HOST})') from None
    if not found:
        raise ConfigError(f"parameter 'host': {describe(host)} resolves to no address")
    return host


@dataclass(frozen=True)
class BridgeParams(PayloadParams):
    backend: str = param('sim', "Controller: 'sim' (emulator on 127.0.0.1) or 'fr5' (the arm)",
                         read_only=True, choices=BACKEND_HOSTS)
    host: str = param('', 'Controller address: an IP address, or a host name that resolves at '
                      'start-up; empty = by backend (sim 127.0.0.1, fr5 '
                      f'{DEFAULT_ARM_HOST})', read_only=True)
    rpc_port: int = param(RPC_PORT, 'XML-RPC command port', minimum=1, maximum=65535,
                          read_only=True)
    state_port: int = param(STATE_PORT, 'Real-time state push port', minimum=1, maximum=65535,
                            read_only=True)
    rpc_timeout_s: float = param(0.5, 'Socket timeout of one XML-RPC call', unit='s',
                                 minimum=0.01, maximum=10.0, read_only=True)
    cmd_period_s: float = param(0.008, 'Servo period = ServoCart cmdT (vendor range 1-16 ms)',
                                unit='s', minimum=0.001, maximum=0.016, read_only=True)
    state_period_ms: int = param(8, 'State push period requested at activation', unit='ms',
                                 minimum=1, maximum=100, read_only=True)
    tool_x_mm: float = param(DEFAULT_TOOL_COORD[0], 'Probe TCP relative to the flange: x',
                             unit='mm', minimum=-500.0, maximum=500.0, read_only=True)
    tool_y_mm: float = param(DEFAULT_TOOL_COORD[1], 'Probe TCP relative to the flange: y',
                             unit='mm', minimum=-500.0, maximum=500.0, read_only=True)
    tool_z_mm: float = param(DEFAULT_TOOL_COORD[2], 'Probe TCP relative to the flange: z',
                             unit='mm', minimum=-500.0, maximum=500.0, read_only=True)
    tool_rx_deg: float = param(DEFAULT_TOOL_COORD[3], 'Probe TCP relative to the flange: rx',
                               unit='deg', minimum=-180.0, maximum=180.0, read_only=True)
    tool_ry_deg: float = param(DEFAULT_TOOL_COORD[4], 'Probe TCP relative to the flange: ry',
                               unit='deg', minimum=-180.0, maximum=180.0, read_only=True)
    tool_rz_deg: float = param(DEFAULT_TOOL_COORD[5], 'Probe TCP relative to the flange: rz',
                               unit='deg', minimum=-180.0, maximum=180.0, read_only=True)
    tool_id: int = param(1, 'Tool coordinate number given to SetToolCoord', minimum=1,
                         maximum=15, read_only=True)
    max_step_mm: float = param(0.08, 'Cap on each linear increment per servo period', unit='mm',
                               minimum=0.0, maximum=1.0, read_only=True)
    max_step_deg: float = param(0.04, 'Cap on each angular increment per servo period',
                                unit='deg', minimum=0.0, maximum=1.0, read_only=True)
    max_step_delta_mm: float = param(0.008, 'Cap on the change of a linear increment from one '
                                     'period to the next (acceleration)', unit='mm',
                                     minimum=0.0001, maximum=1.0, read_only=True)
    max_step_delta_deg: float = param(0.004, 'Cap on the change of an angular increment from '
                                      'one period to the next', unit='deg', minimum=0.0001,
                                      maximum=1.0, read_only=True)
    cmd_timeout_s: float = param(0.05, 'No fresh safety/cmd_twist for this long: stop servoing',
                                 unit='s', minimum=0.002, maximum=HARD_MAX_CMD_TIMEOUT_S,
                                 read_only=True)
    state_timeout_s: float = param(0.05, 'Newest state frame older than this: link stale, stop '
                                   'servoing', unit='s', minimum=0.002,
                                   maximum=HARD_MAX_STATE_TIMEOUT_S, read_only=True)
    status_rate_hz: float = param(10.0, 'Heartbeat rate of fr5/status (also sent on change)',
                                  unit='Hz', minimum=1.0, maximum=100.0, read_only=True)
    probe_frame: str = param('probe', 'Frame of ft/wrench and of accepted safety/cmd_twist',
                             read_only=True)
    base_frame: str = param('fr5_base', 'Frame of fr5/tcp_pose (the robot base)',
                            read_only=True)
    tare_at_start: bool = param(True, 'Working-pose tare (FT_SetZero) in the first activation, '
                                'before any ft/wrench is published; the probe must be free of '
                                'contact at start-up', read_only=True)
    auto_enable: bool = param(True, 'Run the activation sequence at start and after a link loss '
                              'or a cleared fault; false: only fr5/enable activates',
                              read_only=True)
    wrench_source: str = param('controller', "The stack's one ft/wrench source: controller "
                               "(this node publishes the controller's F/T) or sensor (ft_driver "
                               'publishes the F/T sensor on its own link; this node publishes '
                               'none)', read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        if self.wrench_source not in ('controller', 'sensor'):
            raise ParameterValueError('wrench_source', f"'controller' or 'sensor', got "
                                      f'{self.wrench_source!r}')
        if self.max_step_mm / self.cmd_period_s > HARD_MAX_LINEAR_SPEED_MM_S + 1e-9:
            raise ParameterValueError('max_step_mm', f'{self.max_step_mm} mm per '
                                      f'{self.cmd_period_s} s exceeds '
                                      f'{HARD_MAX_LINEAR_SPEED_MM_S:g} mm/s')
        if self.max_step_deg / self.cmd_period_s > HARD_MAX_ANGULAR_SPEED_DEG_S + 1e-9:
            raise ParameterValueError('max_step_deg', f'{self.max_step_deg} deg per '
                                      f'{self.cmd_period_s} s exceeds '
                                      f'{HARD_MAX_ANGULAR_SPEED_DEG_S:g} deg/s')
        if self.cmd_timeout_s < 2.0 * self.cmd_period_s:
            raise ParameterValueError('cmd_timeout_s', 'must cover at least two servo periods '
                                      f'({2.0 * self.cmd_period_s:g} s)')
        if self.state_timeout_s < 2.0e-3 * self.state_period_ms:
            raise ParameterValueError('state_timeout_s', 'must cover at least two state '
                                      f'periods ({2.0e-3 * self.state_period_ms:g} s)')
        for name in ('probe_frame', 'base_frame'):
            if not getattr(self, name):
                raise ParameterValueError(name, 'must not be empty')
        if self.host and (why := host_problem(self.host)):
            raise ParameterValueError('host', why)

    @property
    def resolved_host(self) -> str:
        return self.host or BACKEND_HOSTS[self.backend]

    @property
    def tool_coord(self) -> list[float]:
        """SetToolCoord's t_coord: [x, y, z mm, rx, ry, rz deg] of the TCP in the flange frame."""
        return [self.tool_x_mm, self.tool_y_mm, self.tool_z_mm,
                self.tool_rx_deg, self.tool_ry_deg, self.tool_rz_deg]

    def servo_limits(self) -> ServoLimits:
        names = {f.name for f in dataclasses.fields(ServoLimits)}
        return ServoLimits(**{n: getattr(self, n) for n in names})

    def session_config(self) -> SessionConfig:
        return SessionConfig(tool_id=self.tool_id, tool_coord=tuple(self.tool_coord),
                             state_period_ms=self.state_period_ms,
                             tare_at_start=self.tare_at_start, auto_enable=self.auto_enable,
                             payload=self.payload)

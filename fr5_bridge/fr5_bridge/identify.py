"""``fr5_payload_identify``: identify the probe's mass and centre of mass on the arm (no ROS).

With the probe in the air and the bridge not running, the tool activates the controller the way
the bridge does (enable, the probe TCP as the tool, F/T data in the tool frame; no tare: the fit
finds the sensor's bias), then moves the wrist joints through a few poses around the current one
with blocking MoveJ (``--amplitude-deg`` on j4 and j5 alone, and two poses that turn j4, j5 and j6
together), settles in each, averages ``FT_GetForceTorqueRCS`` and reads ``GetActualTCPPose``,
returns to the start pose and fits the payload (:func:`rus_common.payload.identify_payload`).
It prints the poses, the fit and its residuals, and the bridge parameters as a YAML snippet;
``--write FILE`` puts them into that file's ``fr5_bridge: ros__parameters:`` block, comments
kept.

The tilts turn the probe about the wrist axes, which moves the probe face: it must be free of
contact with room to swing (``--lift-mm`` first raises the start pose along the base z axis).
The arm moves: the tool asks for confirmation unless ``--yes``.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from fr5_bridge.client import RpcClient
from fr5_bridge.errors import ControllerRpcError
from fr5_bridge.params import BridgeParams
from fr5_bridge.session import SessionConfig, activation_calls, run_calls
from rus_common.payload import (
    STANDARD_GRAVITY_M_S2,
    PayloadError,
    PayloadFit,
    StaticSample,
    identify_payload,
)

# The teach pendant's joint limits (shared/reference/fr5_protocol.md §4.2), used when the
# controller does not answer GetJointSoftLimitDeg.
PENDANT_LIMITS_DEG = ((-174.0, 174.0), (-264.0, 84.0), (-159.0, 159.0), (-264.0, 84.0),
                      (-174.0, 174.0), (-174.0, 174.0))
LIMIT_MARGIN_DEG = 2.0
STILL_MM, STILL_DEG = 0.1, 0.05      # the pose may change this little while a pose is averaged
PARAM_KEYS = ('payload_mass_kg', 'payload_cog_x_mm', 'payload_cog_y_mm', 'payload_cog_z_mm')


class IdentifyError(RuntimeError):
    """The identification could not run (limits, motion, controller)."""


@dataclass(frozen=True)
class Plan:
    """How to move and sample. Angles in deg, times in s, speeds in % of the arm's maximum."""

    amplitude_deg: float = 25.0
    lift_mm: float = 0.0
    vel_pct: float = 20.0
    settle_s: float = 0.5
    average_s: float = 0.5
    poll_s: float = 0.005


def wrist_offsets(amplitude_deg: float) -> list[tuple[float, float, float]]:
    """Offsets of (j4, j5, j6) [deg] from the start pose: the start, each of j4 and j5 by
    +-amplitude (tilts about two axes), and two that turn all three together (tilts between
    those axes, and a turn about the beam while tilted)."""
    a = amplitude_deg
    return [(0.0, 0.0, 0.0), (a, 0.0, 0.0), (-a, 0.0, 0.0), (0.0, a, 0.0), (0.0, -a, 0.0),
            (a, a, a), (-a, -a, -a)]


def joint_limits(rpc: RpcClient) -> list[tuple[float, float]]:
    try:
        v = [float(x) for x in rpc.get('GetJointSoftLimitDeg', 1)]
    except ControllerRpcError:
        return list(PENDANT_LIMITS_DEG)
    if len(v) != 12:
        return list(PENDANT_LIMITS_DEG)
    return [(v[2 * i], v[2 * i + 1]) for i in range(6)]


def plan_poses(q0: Sequence[float], amplitude_deg: float,
               limits: Sequence[tuple[float, float]]) -> list[list[float]]:
    """The joint targets [deg] around ``q0``; raises :class:`IdentifyError` when one leaves the
    limits (less a margin)."""
    out = []
    for off in wrist_offsets(amplitude_deg):
        q = list(q0)
        for i, d in zip((3, 4, 5), off, strict=True):
            q[i] += d
        for i, (lo, hi) in enumerate(limits):
            if not lo + LIMIT_MARGIN_DEG <= q[i] <= hi - LIMIT_MARGIN_DEG:
                raise IdentifyError(f'j{i + 1} = {q[i]:.1f} deg would leave its limits '
                                    f'[{lo:g}, {hi:g}]: start from another pose or lower '
                                    '--amplitude-deg')
        out.append(q)
    return out


class Identifier:
    """The moves and the sampling over ``rpc`` (short calls) and ``motion`` (blocking MoveJ: a
    client whose timeout covers a move)."""

    def __init__(self, rpc: RpcClient, motion: RpcClient, params: BridgeParams, plan: Plan, *,
                 say: Callable[[str], None] = print,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.rpc, self.motion, self.params, self.plan = rpc, motion, params, plan
        self.say, self.sleep = say, sleep

    def activate(self) -> None:
        """The bridge's activation without the tare: enabled, the probe TCP as the tool, F/T
        in the tool frame, no motion or servo mode left."""
        cfg = SessionConfig(tool_id=self.params.tool_id, tool_coord=tuple(self.params.tool_coord),
                            state_period_ms=self.params.state_period_ms)
        run_calls(activation_calls(cfg, tare=False), self.rpc, sleep=self.sleep,
                  note=lambda text: self.say(f'note: {text}'))

    def joints(self) -> list[float]:
        return [float(v) for v in self.rpc.get('GetActualJointPosDegree', 1)]

    def move(self, q: Sequence[float]) -> None:
        """Blocking MoveJ to ``q`` [deg], then wait for motion done and ``settle_s``."""
        desc = [float(v) for v in self.rpc.get('GetForwardKin', [float(v) for v in q])]
        self.motion.command('MoveJ', [float(v) for v in q], desc, self.params.tool_id, 0,
                            float(self.plan.vel_pct), 0.0, 100.0, [0.0] * 4, -1.0, 0, [0.0] * 6)
        end = time.monotonic() + 5.0
        while self.rpc.get('GetRobotMotionDone')[0] != 1:
            if time.monotonic() > end:
                raise IdentifyError('the arm did not report motion done 5 s after MoveJ')
            self.sleep(0.02)
        self.sleep(self.plan.settle_s)

    def sample(self) -> StaticSample:
        """The mean F/T over ``average_s`` and the TCP pose, checked to be still."""
        pose0 = [float(v) for v in self.rpc.get('GetActualTCPPose', 1)]
        total, n = [0.0] * 6, 0
        end = time.monotonic() + self.plan.average_s
        while n == 0 or time.monotonic() < end:
            ft = self.rpc.get('FT_GetForceTorqueRCS', 1)
            total = [t + float(v) for t, v in zip(total, ft, strict=True)]
            n += 1
            self.sleep(self.plan.poll_s)
        pose1 = [float(v) for v in self.rpc.get('GetActualTCPPose', 1)]
        moved_mm = math.dist(pose0[:3], pose1[:3])
        moved_deg = max(abs((b - a + 180.0) % 360.0 - 180.0)
                        for a, b in zip(pose0[3:], pose1[3:], strict=True))
        if moved_mm > STILL_MM or moved_deg > STILL_DEG:
            raise IdentifyError(f'the arm moved {moved_mm:.2f} mm / {moved_deg:.3f} deg while '
                                'sampling: raise --settle-s')
        return StaticSample.from_pose(pose1, [t / n for t in total])

    def run(self) -> tuple[list[StaticSample], list[list[float]]]:
        """Activate, move through the poses, sample, return to the start. On any failure the
        arm is stopped (StopMotion) and the error raised."""
        self.activate()
        start = self.joints()
        try:
            centre = start
            if self.plan.lift_mm:
                centre = [float(v) for v in self.rpc.get(
                    'GetInverseKin', 1, [0.0, 0.0, float(self.plan.lift_mm), 0.0, 0.0, 0.0], -1)]
                self.say(f'lifting {self.plan.lift_mm:g} mm')
            poses = plan_poses(centre, self.plan.amplitude_deg, joint_limits(self.rpc))
            if self.plan.lift_mm:
                self.move(centre)
            samples = []
            for i, q in enumerate(poses):
                self.move(q)
                samples.append(self.sample())
                w = samples[-1].wrench
                self.say(f'pose {i + 1}/{len(poses)}: j4..j6 {q[3]:7.2f} {q[4]:7.2f} {q[5]:7.2f}'
                         f' deg  F {w[0]:+7.3f} {w[1]:+7.3f} {w[2]:+7.3f} N  '
                         f'T {w[3]:+7.4f} {w[4]:+7.4f} {w[5]:+7.4f} N m')
            if self.plan.lift_mm:
                self.move(centre)
            self.move(start)
        except BaseException:
            try:
                self.rpc.command('StopMotion')
            except ControllerRpcError:
                pass
            raise
        return samples, poses


# ====================================================================== output
def param_values(fit: PayloadFit) -> dict[str, float]:
    p = fit.payload
    x, y, z = p.cog_mm
    # (+ 0.0: no '-0.0' in the file)
    return {'payload_mass_kg': round(p.mass_kg, 4) + 0.0, 'payload_cog_x_mm': round(x, 1) + 0.0,
            'payload_cog_y_mm': round(y, 1) + 0.0, 'payload_cog_z_mm': round(z, 1) + 0.0}


def report(fit: PayloadFit) -> str:
    p = fit.payload
    lines = [f'mass {p.mass_kg:.4f} kg (weight {p.mass_kg * fit.gravity_m_s2:.3f} N), centre '
             f'of mass {", ".join(f"{v:+.1f}" for v in p.cog_mm)} mm from the TCP (probe frame)',
             f'sensor bias F {", ".join(f"{v:+.3f}" for v in fit.force_bias_n)} N, T '
             f'{", ".join(f"{v:+.4f}" for v in fit.torque_bias_nm)} N m',
             f'residuals {fit.force_rms_n:.4f} N, {fit.torque_rms_nm:.5f} N m rms over '
             f'{fit.samples} poses (tilt spread {fit.tilt_spread_deg[0]:.1f}, '
             f'{fit.tilt_spread_deg[1]:.1f} deg)']
    for i, (rf, rt) in enumerate(zip(fit.force_residuals_n, fit.torque_residuals_nm,
                                     strict=True)):
        lines.append(f'  pose {i + 1}: |dF| {math.hypot(*rf):.4f} N  |dT| '
                     f'{math.hypot(*rt):.5f} N m')
    return '\n'.join(lines)


def yaml_snippet(values: dict[str, float]) -> str:
    return 'fr5_bridge:\n  ros__parameters:\n' + ''.join(
        f'    {k}: {v}\n' for k, v in values.items())


def write_params(path: Path, values: dict[str, float], comment: str = '') -> None:
    """Set ``values`` in the ``fr5_bridge: ros__parameters:`` block of the YAML file at
    ``path``, keeping every other line (comments included); keys it lacks are appended to the
    block. The first key written gets ``comment`` as its trailing comment when it had none."""
    lines = path.read_text().splitlines(keepends=True)
    node_at = next((i for i, ln in enumerate(lines) if re.match(r'fr5_bridge:\s*(#.*)?$', ln)),
                   None)
    if node_at is None:
        raise IdentifyError(f'{path}: no top-level fr5_bridge: block')
    params_at = next((i for i in range(node_at + 1, len(lines))
                      if re.match(r'\s+ros__parameters:\s*(#.*)?$', lines[i])), None)
    if params_at is None:
        raise IdentifyError(f'{path}: no ros__parameters: under fr5_bridge:')
    end = len(lines)
    indent = None
    for i in range(params_at + 1, len(lines)):
        m = re.match(r'(\s*)\S', lines[i])
        if m is None:
            continue
        if lines[i].lstrip().startswith('#'):
            continue
        if indent is None:
            indent = m.group(1)
        if len(m.group(1)) < len(indent):
            end = i
            break
    indent = indent or '    '
    todo = dict(values)
    for i in range(params_at + 1, end):
        m = re.match(rf'({indent})(\w+)(:\s*)([^#\n]*?)(\s*#.*)?(\n?)$', lines[i])
        if m and m.group(2) in todo:
            old, new = m.group(4), str(todo.pop(m.group(2)))
            tail = m.group(5) or ''
            if tail:     # keep the comment's column where the new value leaves room
                gap = len(tail) - len(tail.lstrip())
                tail = ' ' * max(1, gap + len(old) - len(new)) + tail.lstrip()
            lines[i] = f'{m.group(1)}{m.group(2)}{m.group(3)}{new}{tail}{m.group(6)}'
    last = end
    while last > params_at + 1 and not lines[last - 1].strip():
        last -= 1
    if last and not lines[last - 1].endswith('\n'):
        lines[last - 1] += '\n'
    added = [f'{indent}{k}: {v}\n' for k, v in todo.items()]
    if added and comment:
        added[0] = added[0].rstrip('\n') + f'  # {comment}\n'
    lines[last:last] = added
    text = ''.join(lines)
    got = yaml.safe_load(text)['fr5_bridge']['ros__parameters']
    if any(got.get(k) != v for k, v in values.items()):
        raise IdentifyError(f'{path}: the values did not read back ({got})')
    path.write_text(text)


def load_params(config: Path | None, host: str | None, rpc_port: int | None) -> BridgeParams:
    values = {}
    if config is not None:
        doc = yaml.safe_load(config.read_text()) or {}
        values = dict((doc.get('fr5_bridge') or {}).get('ros__parameters') or {})
    if host is not None:
        values['host'] = host
    if rpc_port is not None:
        values['rpc_port'] = rpc_port
    return BridgeParams(**values)


def identify(params: BridgeParams, plan: Plan, *, gravity_m_s2: float = STANDARD_GRAVITY_M_S2,
             say: Callable[[str], None] = print) -> PayloadFit:
    """Run the moves against the controller of ``params`` and fit. Raises
    :class:`IdentifyError`, :class:`~rus_common.payload.PayloadError` or
    :class:`~fr5_bridge.errors.ControllerRpcError`."""
    host = params.resolved_host
    move_s = 1.875 * (2 * plan.amplitude_deg + abs(plan.lift_mm) / 5.0) / (
        180.0 * plan.vel_pct / 100.0)
    rpc = RpcClient(host, params.rpc_port, max(params.rpc_timeout_s, 1.0))
    motion = RpcClient(host, params.rpc_port, move_s + 10.0)
    try:
        samples, _ = Identifier(rpc, motion, params, plan, say=say).run()
    finally:
        rpc.close()
        motion.close()
    return identify_payload(samples, gravity_m_s2=gravity_m_s2)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog='fr5_payload_identify', description=__doc__.split('\n\n')[1],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--config', type=Path, help="the bridge's YAML (host, ports, tool frame); "
                    'default: the bridge defaults (sim on 127.0.0.1)')
    ap.add_argument('--host', help='controller address (overrides the config)')
    ap.add_argument('--rpc-port', type=int, help='XML-RPC port (overrides the config)')
    ap.add_argument('--amplitude-deg', type=float, default=Plan.amplitude_deg,
                    help='wrist joint offsets, deg (default %(default)s)')
    ap.add_argument('--lift-mm', type=float, default=Plan.lift_mm,
                    help='raise the start pose along base z first, mm (default %(default)s)')
    ap.add_argument('--vel', type=float, default=Plan.vel_pct,
                    help='MoveJ speed, %% of the maximum (default %(default)s)')
    ap.add_argument('--settle-s', type=float, default=Plan.settle_s)
    ap.add_argument('--average-s', type=float, default=Plan.average_s)
    ap.add_argument('--gravity', type=float, default=STANDARD_GRAVITY_M_S2, help='m/s^2')
    ap.add_argument('--write', type=Path, metavar='FILE',
                    help="set the identified values in FILE's fr5_bridge ros__parameters")
    ap.add_argument('--yes', action='store_true', help='do not ask before moving the arm')
    args = ap.parse_args(argv)
    try:
        params = load_params(args.config, args.host, args.rpc_port)
        plan = Plan(args.amplitude_deg, args.lift_mm, args.vel, args.settle_s, args.average_s)
    except (ValueError, OSError, yaml.YAMLError) as exc:
        print(f'fr5_payload_identify: {exc}', file=sys.stderr)
        return 2
    print(f'controller {params.resolved_host}:{params.rpc_port}, tool {params.tool_id} = '
          f'{params.tool_coord}; wrist offsets +-{plan.amplitude_deg:g} deg')
    if not args.yes:
        print('The arm will move (the probe must be in the air, the bridge stopped). '
              'Continue? [y/N] ', end='', flush=True)
        if sys.stdin.readline().strip().lower() not in ('y', 'yes'):
            print('not moving')
            return 1
    try:
        fit = identify(params, plan, gravity_m_s2=args.gravity)
    except (IdentifyError, PayloadError, ControllerRpcError) as exc:
        print(f'fr5_payload_identify: {exc}', file=sys.stderr)
        return 1
    values = param_values(fit)
    print(report(fit))
    print(yaml_snippet(values), end='')
    if args.write is not None:
        try:
            write_params(args.write, values)
        except (IdentifyError, OSError, yaml.YAMLError) as exc:
            print(f'fr5_payload_identify: {exc}', file=sys.stderr)
            return 1
        print(f'written to {args.write}')
    return 0


if __name__ == '__main__':
    sys.exit(main())

"""The force bench on the lockstep runner: the sim_force stack's cores on one simulated clock.

:class:`LockstepBench` is :class:`experiments.live.LiveBench` without the transport: the force
bench world (its F/T bias seed), the FR5 controller emulator, the bridge's activation, tare,
gravity compensation and servo shaping, force_admittance and safety_supervisor
(``experiments.lockstep.LockstepRig``, no frames, no commander), with the nodes' parameters read
from ``config/``. The experimenter's actions are the live ones, applied as the nodes apply them:
the admittance set point and loop switch replace the core's parameters (the node's
``set_parameters`` does the same), a syringe event goes to the world's syringe at the current
time (phantom_sim's ``sim/syringe_cmd``). ``sleep`` advances simulated time, so a 30 s hold takes
a second or two of wall time and the same seed gives the same numbers.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from experiments.bench import NS, Bench, BenchError
from experiments.lockstep import LockstepRig, RigConfig, RigParams
from ft_driver.params import FtDriverParams
from rus_common.schema import from_params_file
from safety_supervisor.supervisor import Level
from sim_phantom.world import WorldConfig

CONFIG = Path(__file__).resolve().parents[2] / 'config'


class LockstepBench(Bench):
    """One session: a fresh force-bench world with its seed, tared at activation."""

    def __init__(self, seed: int, log_dir: Path | None = None, *, state_period_ms: int = 8,
                 wrench_source: str = 'controller', config_dir: Path = CONFIG) -> None:
        """``wrench_source``: 'controller' (ft/wrench from the 8 ms state push) or 'sensor'
        (the F/T sensor at 1 kHz through ft_driver's cores, ``config/ft_driver.yaml``'s axes
        and tare; experiments.lockstep.SensorPath)."""
        self.seed = seed
        self.log_dir = log_dir      # nothing is written: the runs are reproducible from the seed
        params = RigParams.from_config(
            config_dir, fr5_bridge={'state_period_ms': state_period_ms})
        sensor = {}
        if wrench_source == 'sensor':
            ft = from_params_file(FtDriverParams, config_dir / 'ft_driver.yaml', 'ft_driver')
            sensor = {'sensor_rate_hz': ft.rate_hz, 'sensor_axes': ft.axes,
                      'sensor_tare_samples': ft.tare_samples}
        self.rig = LockstepRig(params, RigConfig(
            world=WorldConfig(scene='force_bench', seed=seed), frame_period_s=0.0,
            wrench_source=wrench_source, **sensor))
        self._sample_ns = (self.rig.sensor.period_ns if self.rig.sensor is not None
                           else state_period_ms * 1_000_000)

    def __enter__(self) -> LockstepBench:
        return self

    def __exit__(self, *exc) -> None:
        pass

    def now_ns(self) -> int:
        return self.rig.t_ns

    def sleep(self, seconds: float) -> None:
        self.rig.run(seconds)

    def wait_ready(self, timeout_s: float = 60.0) -> None:
        """Until the supervisor is OK or WARN with wrenches recorded (the live bench's check)."""
        waited = 0.0
        while waited < timeout_s:
            self.sleep(0.1)
            waited += 0.1
            tr = self.rig.trace
            if tr.level and tr.level[-1] in (int(Level.OK), int(Level.WARN)):
                return
        raise BenchError(f'supervisor not OK after {timeout_s:g} s: '
                         f'{self.rig.trace.level_changes[-3:]}')

    def set_admittance(self, *, force_target_n: float | None = None,
                       enabled: bool | None = None) -> None:
        changes = {k: v for k, v in (('force_target_n', force_target_n),
                                     ('enabled', enabled)) if v is not None}
        p = self.rig.params
        try:
            admittance = dataclasses.replace(p.admittance, **changes)
        except ValueError as exc:        # the schema's range check, as set_parameters refuses
            raise BenchError(f'force_admittance refused the parameters: {exc}') from exc
        self.rig.params = dataclasses.replace(p, admittance=admittance)

    def syringe(self, volume_ml: float, duration_s: float) -> int:
        """Start a syringe event now; returns its start time (bench clock, ns)."""
        world = self.rig.world
        world.syringe.command(world.t_ns, float(volume_ml), float(duration_s))
        return self.rig.t_ns

    def recent_force(self, window_s: float) -> tuple[np.ndarray, np.ndarray]:
        tr = self.rig.trace
        n = int(window_s * NS / self._sample_ns) + 2
        t = np.array(tr.force_t_ns[-n:], dtype=np.int64)
        f = np.array(tr.force_n[-n:])
        sel = t >= (t[-1] - int(window_s * NS) if t.size else 0)
        return t[sel], f[sel]

    def arrays(self, since_ns: int = 0) -> dict[str, np.ndarray]:
        tr = self.rig.trace
        t = np.array(tr.force_t_ns, dtype=np.int64)
        tt = np.array(tr.tcp_t_ns, dtype=np.int64)
        sel, tsel = t >= since_ns, tt >= since_ns
        return {'force_t': t[sel], 'force_n': np.array(tr.force_n)[sel],
                'tcp_t': tt[tsel], 'tcp_z': np.array(tr.tcp_z_m)[tsel]}

    def safety_log(self) -> list[tuple[int, int, str]]:
        return list(self.rig.trace.level_changes)

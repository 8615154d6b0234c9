"""ROS 2 node running the F* search on a live stack (simulated or real), then exiting.

It commands nothing but the admittance set point, through force_admittance's own parameter
service (the envelope, 0.5-4.0 N, is enforced there and by the supervisor), reads ``force/state``
and ``us/features``, and at the end sets F* (``apply_result``) or restores the set point it found.
Exit code 0 with an F*, 3 without one.

    scripts/run_nodes --stack sim_fstar --until fstar_search      # on the simulated phantom
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.node import Node

from rus_common import qos
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_common.schema import ParameterValueError, param, validate
from rus_interfaces.msg import ForceState, ImageFeatures
from us_perception.fstar import SAFE_MAX_N, SAFE_MIN_N, FStarParams, FStarSearch, write_report

EXIT_NO_FSTAR = 3
CALL_RETRY_NS = 5_000_000_000     # a parameter call with no reply after this is sent again


@dataclass(frozen=True)
class FStarNodeParams:
    force_min_n: float = param(0.5, 'First set point', unit='N', minimum=SAFE_MIN_N,
                               maximum=SAFE_MAX_N, read_only=True)
    force_max_n: float = param(4.0, 'Last set point', unit='N', minimum=SAFE_MIN_N,
                               maximum=SAFE_MAX_N, read_only=True)
    force_step_n: float = param(0.25, 'Set-point step', unit='N', minimum=0.05, maximum=3.5,
                                read_only=True)
    settle_band_n: float = param(0.05, 'Settled when |F* - |F|| stays within this band',
                                 unit='N', minimum=0.01, maximum=0.5, read_only=True)
    settle_hold_s: float = param(1.0, '... for this long', unit='s', minimum=0.1, maximum=30.0,
                                 read_only=True)
    settle_timeout_s: float = param(60.0, 'Measure anyway after this long', unit='s',
                                    minimum=1.0, maximum=600.0, read_only=True)
    approach_timeout_s: float = param(180.0, 'The same for the first level (the probe may start '
                                      'in the air)', unit='s', minimum=1.0, maximum=900.0,
                                      read_only=True)
    measure_s: float = param(3.0, 'Averaging time per level', unit='s', minimum=0.2,
                             maximum=120.0, read_only=True)
    min_pass_fraction: float = param(0.9, 'A level counts when this fraction of its frames '
                                     'passes the coupling gate', minimum=0.01, maximum=1.0,
                                     read_only=True)
    delta_min: float = param(0.01, 'Smallest delta_Q', minimum=0.0001, maximum=0.5,
                             read_only=True)
    k_sigma: float = param(2.0, 'delta_Q in frame-noise standard deviations', minimum=0.1,
                           maximum=10.0, read_only=True)
    apply_result: bool = param(True, 'Leave the admittance at F* (else restore its set point)',
                               read_only=True)
    admittance_node: str = param('force_admittance', 'Node whose force_target_n is stepped',
                                 read_only=True)
    output_dir: str = param('', "Write fstar.{csv,md,png} here ('' = no files)",
                            read_only=True)
    ready_timeout_s: float = param(60.0, 'Give up if force/state or us/features do not arrive',
                                   unit='s', minimum=1.0, maximum=600.0, read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        if self.force_max_n < self.force_min_n:
            raise ParameterValueError('force_max_n', 'must be >= force_min_n')

    def search_params(self) -> FStarParams:
        n = int(math.floor((self.force_max_n - self.force_min_n) / self.force_step_n + 1e-9)) + 1
        forces = tuple(float(round(self.force_min_n + i * self.force_step_n, 4))
                       for i in range(n))
        return FStarParams(forces_n=forces, settle_band_n=self.settle_band_n,
                           settle_hold_s=self.settle_hold_s,
                           settle_timeout_s=self.settle_timeout_s,
                           approach_timeout_s=self.approach_timeout_s, measure_s=self.measure_s,
                           min_pass_fraction=self.min_pass_fraction, delta_min=self.delta_min,
                           k_sigma=self.k_sigma)


def _double(name: str, value: float) -> Parameter:
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                     double_value=float(value)))


class FStarSearchNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('fstar_search', **kwargs)
        self.params = p = declare(self, FStarNodeParams)
        self.search_params = p.search_params()
        self.search: FStarSearch | None = None
        self._set = self.create_client(SetParameters, f'{p.admittance_node}/set_parameters')
        self._get = self.create_client(GetParameters, f'{p.admittance_node}/get_parameters')
        self._commanded: float | None = None
        self._pending: tuple | None = None
        self._original: float | None = None
        self._seen_force = self._seen_features = False
        self._exit_code: int | None = None
        self._t0 = self._now()
        self.create_subscription(ForceState, 'force/state', self._on_force, qos.state_stream())
        self.create_subscription(ImageFeatures, 'us/features', self._on_features,
                                 qos.state_stream())
        self.create_timer(0.05, self._tick)
        self.get_logger().info(
            f'F* search over {len(self.search_params.forces_n)} set points '
            f'{self.search_params.forces_n[0]:g}-{self.search_params.forces_n[-1]:g} N, '
            f'{p.measure_s:g} s each once settled')

    def _now(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_force(self, msg: ForceState) -> None:
        self._seen_force = True
        if self.search is not None and self._commanded is not None \
                and self._pending is None and math.isclose(msg.force_target_n, self._commanded):
            self.search.on_force(self._now(), msg.force_norm_n)

    def _on_features(self, msg: ImageFeatures) -> None:
        self._seen_features = True
        if self.search is not None:
            self.search.on_features(self._now(), msg.coupling_quality,
                                    msg.gate_reason != 'no_coupling')

    def _call(self, kind: str, request) -> None:
        client = self._set if kind == 'set' else self._get
        self._pending = (kind, client.call_async(request), request, self._now())

    def _call_set(self, value: float) -> None:
        self._call('set', SetParameters.Request(parameters=[_double('force_target_n', value)]))

    def _reply(self):
        """The finished call's (kind, response), or None while it runs or when there is none."""
        if self._pending is None:
            return None
        kind, future, request, sent_ns = self._pending
        if not future.done():
            if self._now() - sent_ns > CALL_RETRY_NS:
                # An idempotent call; a Fast DDS reply can be lost when the reply reader was
                # not matched yet (ros2/rclpy#1191): ask again.
                (self._set if kind == 'set' else self._get).remove_pending_request(future)
                self.get_logger().warning(f'{kind}_parameters: no reply in '
                                          f'{CALL_RETRY_NS * 1e-9:g} s, asking again')
                self._call(kind, request)
            return None
        self._pending = None
        res = future.result()
        if kind == 'set' and (res is None or not all(r.successful for r in res.results)):
            why = res.results[0].reason if res is not None and res.results else 'no reply'
            self.get_logger().fatal(f'{self.params.admittance_node} refused force_target_n = '
                                    f'{self._commanded} N: {why}')
            raise SystemExit(1)
        return kind, res

    def _tick(self) -> None:
        reply = self._reply()
        if self._pending is not None:
            return
        if self._exit_code is not None:
            raise SystemExit(self._exit_code)          # the final set point is acknowledged
        if self.search is None:
            if reply is not None and reply[0] == 'get':
                values = reply[1].values if reply[1] is not None else []
                self._original = values[0].double_value if values else None
                self.search = FStarSearch(self.search_params, self._now())
                self.get_logger().info(f'ready; set point was {self._original} N')
            else:
                self._start_when_ready()
            return
        if self.search.done:
            self._finish()
            return
        target = self.search.set_point()
        if target != self._commanded:
            self.get_logger().info(f'set point {target:g} N')
            self._commanded = target
            self._call_set(target)

    def _start_when_ready(self) -> None:
        ready = (self._seen_force and self._seen_features and self._set.service_is_ready()
                 and self._get.service_is_ready())
        if ready:
            self._call('get', GetParameters.Request(names=['force_target_n']))
        elif (self._now() - self._t0) / 1e9 > self.params.ready_timeout_s:
            self.get_logger().fatal(
                f'not ready after {self.params.ready_timeout_s:g} s: force/state '
                f'{"seen" if self._seen_force else "missing"}, us/features '
                f'{"seen" if self._seen_features else "missing"}, '
                f'{self.params.admittance_node} parameter services '
                f'{"ready" if self._set.service_is_ready() else "missing"}')
            raise SystemExit(1)

    def _finish(self) -> None:
        r = self.search.result
        for lv in r.levels:
            self.get_logger().info(
                f'{lv.force_target_n:5.2f} N: |F| {lv.force_mean_n:.3f} N, Q {lv.quality_mean:.4f}'
                f' +- {lv.quality_sd:.4f} ({lv.frames} frames, gate pass '
                f'{100 * lv.pass_fraction:.0f} %, {"settled" if lv.settled else "NOT settled"} '
                f'after {lv.settle_s:.1f} s)')
        if self.params.output_dir:
            cmd = 'scripts/run_nodes --stack sim_fstar --until fstar_search'
            for path in write_report(r, self.search_params, self.params.output_dir, cmd):
                self.get_logger().info(f'wrote {path}')
        final = r.fstar_n if (r.fstar_n is not None and self.params.apply_result) \
            else self._original
        if r.fstar_n is None:
            self.get_logger().error(f'no F*: {r.reason}')
            self._exit_code = EXIT_NO_FSTAR
        else:
            self.get_logger().info(
                f'F* = {r.fstar_n:g} N (Q_max {r.q_max:.4f}, delta_Q {r.delta_q:.4f}); '
                f'admittance set point -> {final} N')
            self._exit_code = 0
        if final is not None:
            self._commanded = final
            self._call_set(final)


main = main_for('fstar_search', FStarSearchNode)

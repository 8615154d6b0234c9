"""The ROS half of ``rus2``: one short-lived node per command, and the commands on it.

The node is hidden (``_rus2_<pid>``, so ``node list`` leaves it out, as ros2cli's own), offers
no parameter services and no rosout, and is gone when the command ends. Without a daemon the
graph is what this process discovers: the list commands wait ``--spin-time`` for it; commands
on one name wait until that name appears (a topic's publisher, a node's parameter services, a
service) and fail with a message naming it when it does not.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy._rclpy_pybind11 import RCLError
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import NameValidationException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rus_cli import messages, qos_choice
from rus_cli.errors import EXIT_USAGE, CliError
from rus_cli.names import absolute, full_node_name, is_hidden
from rus_cli.rate import RateMeter
from rus_cli.values import describe, dump_yaml, param_file

EXIT_INTERRUPTED = 130
HZ_PRINT_PERIOD_S = 1.0
PARAM_RESPONSE_S = 10.0     # a node's parameter services answer at once when it spins

_KIND_TYPE = {
    'bool': ParameterType.PARAMETER_BOOL, 'integer': ParameterType.PARAMETER_INTEGER,
    'double': ParameterType.PARAMETER_DOUBLE, 'string': ParameterType.PARAMETER_STRING,
    'byte_array': ParameterType.PARAMETER_BYTE_ARRAY,
    'bool_array': ParameterType.PARAMETER_BOOL_ARRAY,
    'integer_array': ParameterType.PARAMETER_INTEGER_ARRAY,
    'double_array': ParameterType.PARAMETER_DOUBLE_ARRAY,
    'string_array': ParameterType.PARAMETER_STRING_ARRAY,
}
_TYPE_KIND = {t: k for k, t in _KIND_TYPE.items()}


class Rus2Node(Node):
    """The command's node, with its own executor and waits bounded in time."""

    def __init__(self) -> None:
        super().__init__(f'_rus2_{os.getpid()}', start_parameter_services=False,
                         enable_rosout=False)
        self.spinner = SingleThreadedExecutor(context=self.context)
        self.spinner.add_node(self)

    def close(self) -> None:
        self.spinner.shutdown()
        self.destroy_node()

    def spin_until(self, condition: Callable[[], bool], timeout_s: float,
                   step_s: float = 0.05) -> bool:
        """Spin until ``condition()`` holds or ``timeout_s`` passes (inf: forever); return it."""
        end = time.monotonic() + timeout_s
        while not condition():
            left = end - time.monotonic()
            if left <= 0.0:
                return condition()
            self.spinner.spin_once(timeout_sec=min(step_s, left))
        return True

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds, step_s=0.1)

    def topic(self, name: str) -> str:
        return _resolved(lambda: self.resolve_topic_name(name), 'topic', name)

    def service(self, name: str) -> str:
        return _resolved(lambda: self.resolve_service_name(name), 'service', name)

    def topic_types(self, topic: str) -> list[str]:
        return dict(self.get_topic_names_and_types()).get(topic, [])

    def client_for(self, srv_type: Any, service: str, timeout_s: float,
                   missing: Callable[[], str]) -> Any:
        """A client of ``service``, once it is there (``timeout_s``); else ``missing()``'s error."""
        client = self.create_client(srv_type, service)
        if not client.wait_for_service(timeout_sec=timeout_s):
            self.destroy_client(client)
            raise CliError(missing())
        return client

    def request(self, client: Any, request: Any, timeout_s: float) -> Any:
        """Call and wait up to ``timeout_s`` for the response."""
        future = client.call_async(request)
        self.spin_until(future.done, timeout_s)
        if not future.done():
            raise CliError(f'no response from {client.srv_name} within {timeout_s:g} s')
        return future.result()


def _resolved(resolve: Callable[[], str], what: str, name: str) -> str:
    try:
        return resolve()
    except (NameValidationException, RCLError, ValueError) as exc:
        raise CliError(f"'{name}' is not a valid {what} name: {exc}", EXIT_USAGE) from None


def _srv_type_name(type_name: str) -> str:
    pkg, name = messages.split_type(type_name, 'srv')
    return f'{pkg}/srv/{name}'


def _msg_type_name(type_name: str) -> str:
    pkg, name = messages.split_type(type_name, 'msg')
    return f'{pkg}/msg/{name}'


# ====================================================================== node
def node_list(n: Rus2Node, args: argparse.Namespace) -> int:
    n.spin_for(args.spin_time)
    names = sorted({full_node_name(ns, name) for name, ns in n.get_node_names_and_namespaces()
                    if args.all or not is_hidden(name)})
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0


# ====================================================================== topic
def topic_list(n: Rus2Node, args: argparse.Namespace) -> int:
    n.spin_for(args.spin_time)
    topics = [(name, types) for name, types in sorted(n.get_topic_names_and_types())
              if args.include_hidden_topics or not is_hidden(name)]
    if args.count_topics:
        print(len(topics))
        return 0
    for name, types in topics:
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def _unknown_topic(topic: str, spin_time_s: float) -> CliError:
    return CliError(f"unknown topic '{topic}': not in the graph after {spin_time_s:g} s "
                    '(rus2 topic list shows the topics there; --spin-time waits longer)')


def topic_info(n: Rus2Node, args: argparse.Namespace) -> int:
    topic = n.topic(args.topic)
    n.spin_for(args.spin_time)       # every endpoint, not only the first one seen
    types = n.topic_types(topic)
    if not types:
        raise _unknown_topic(topic, args.spin_time)
    pubs = n.get_publishers_info_by_topic(topic)
    subs = n.get_subscriptions_info_by_topic(topic)
    print(f'Type: {", ".join(types)}')
    if not args.verbose:
        print(f'Publisher count: {len(pubs)}')
        print(f'Subscription count: {len(subs)}')
        return 0
    for label, endpoints in (('Publisher', pubs), ('Subscription', subs)):
        print(f'\n{label} count: {len(endpoints)}\n')
        for e in endpoints:
            print(f'{e}\n')
    return 0


def _subscription_target(n: Rus2Node, args: argparse.Namespace) -> tuple[str, type]:
    """The topic and message class of ``echo``/``hz``, after waiting for a publisher."""
    topic = n.topic(args.topic)
    cls = messages.interface_class(args.type) if args.type else None
    n.spin_until(lambda: n.count_publishers(topic) > 0, args.spin_time)
    types = n.topic_types(topic)
    if cls is None:
        if not types:
            raise _unknown_topic(topic, args.spin_time)
        if len(types) > 1:
            raise CliError(f"topic '{topic}' carries several types ({', '.join(types)}): name "
                           f'one, rus2 topic {args.verb} {topic} TYPE', EXIT_USAGE)
        cls = messages.interface_class(types[0])
    elif types and _msg_type_name(args.type) not in types:
        raise CliError(f"topic '{topic}' has type {', '.join(types)}, not {args.type}")
    if n.count_publishers(topic) == 0:
        print(f'rus2: no publisher on {topic} yet; waiting for one', file=sys.stderr,
              flush=True)
    return topic, cls


def _subscription_qos(n: Rus2Node, topic: str, args: argparse.Namespace,
                      durability: str | None = None) -> QoSProfile:
    offered = [(e.qos_profile.reliability.name.lower(), e.qos_profile.durability.name.lower())
               for e in n.get_publishers_info_by_topic(topic)]
    rel, dur = qos_choice.choose(offered, args.qos_reliability,
                                 args.qos_durability or durability)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=args.qos_depth,
                      reliability=ReliabilityPolicy[rel.upper()],
                      durability=DurabilityPolicy[dur.upper()])


def _qos_events(topic: str) -> SubscriptionEventCallbacks:
    return SubscriptionEventCallbacks(incompatible_qos=lambda e: print(
        f'rus2: a publisher on {topic} offers a QoS this subscription does not match (policy '
        f'{e.last_policy_kind}); see rus2 topic info {topic} -v and --qos-reliability / '
        '--qos-durability', file=sys.stderr, flush=True))


def _interrupted(wait: Callable[[], Any]) -> bool:
    """Run ``wait``; True if Ctrl-C (or an external shutdown) ended it."""
    try:
        wait()
        return False
    except (KeyboardInterrupt, ExternalShutdownException):
        return True
    except RCLError:
        # SIGTERM: rclpy's handler shuts the context down under the waiting executor.
        if rclpy.ok():
            raise
        return True


def topic_echo(n: Rus2Node, args: argparse.Namespace) -> int:
    topic, cls = _subscription_target(n, args)
    if args.field:
        messages.field_value(cls(), args.field)          # an unknown field fails now
    limit: int | None = args.limit
    received = 0

    def on_message(msg: Any) -> None:
        nonlocal received
        if limit is not None and received >= limit:
            return
        value = messages.field_value(msg, args.field) if args.field else msg
        plain = messages.to_plain(value, args.truncate_length)
        text = dump_yaml(plain) if isinstance(plain, (dict, list)) else \
            dump_yaml(plain).removesuffix('...\n')
        sys.stdout.write(text if text.endswith('\n') else text + '\n')
        sys.stdout.write('---\n')
        sys.stdout.flush()
        received += 1

    n.create_subscription(cls, topic, on_message, _subscription_qos(n, topic, args),
                          event_callbacks=_qos_events(topic))
    timeout = args.timeout if args.timeout else math.inf
    if _interrupted(lambda: n.spin_until(
            lambda: limit is not None and received >= limit, timeout)):
        return 0 if limit is None or received >= limit else EXIT_INTERRUPTED
    if limit is not None and received < limit:
        raise CliError(f'{received} of {limit} message(s) on {topic} within {timeout:g} s')
    return 0


def topic_hz(n: Rus2Node, args: argparse.Namespace) -> int:
    topic, cls = _subscription_target(n, args)
    meter = RateMeter(args.window)
    # Raw: the rate needs arrivals, not deserialized messages. Volatile: a latched sample
    # delivered on joining is old and would shorten the first period.
    n.create_subscription(cls, topic, lambda _raw: meter.add(time.monotonic_ns()),
                          _subscription_qos(n, topic, args, durability='volatile'),
                          event_callbacks=_qos_events(topic), raw=True)
    start = time.monotonic()
    end = start + args.duration if args.duration else math.inf

    def enough() -> bool:
        return args.count is not None and meter.count >= args.count

    def measure() -> None:
        printed_at = 0
        next_print = start + HZ_PRINT_PERIOD_S
        while not enough():
            now = time.monotonic()
            if now >= end:
                return
            if now >= next_print:
                next_print = now + HZ_PRINT_PERIOD_S
                stats = meter.stats()
                fresh = stats is not None and meter.count != printed_at
                print(stats.format() if fresh else 'no new messages', flush=True)
                printed_at = meter.count
            n.spin_until(enough, min(next_print, end) - now)

    _interrupted(measure)
    stats = meter.stats()
    if stats is None:
        raise CliError(f'{meter.count} message(s) on {topic} in '
                       f'{time.monotonic() - start:.1f} s: too few for a rate')
    print(stats.format(), flush=True)
    return 0


# ====================================================================== param
class _Params:
    """Calls to one node's parameter services."""

    def __init__(self, n: Rus2Node, node: str, timeout_s: float) -> None:
        self.n = n
        self.node = absolute(node)
        _resolved(lambda: n.resolve_service_name(f'{self.node}/get_parameters'), 'node', node)
        self.timeout_s = timeout_s

    def _missing(self) -> str:
        if self.node in self.n.get_fully_qualified_node_names():
            return f'node {self.node} offers no parameter services'
        return (f"node '{self.node}' not found: its parameter services did not appear within "
                f'{self.timeout_s:g} s (rus2 node list shows the nodes there)')

    def _call(self, srv_type: Any, service: str, request: Any) -> Any:
        client = self.n.client_for(srv_type, f'{self.node}/{service}', self.timeout_s,
                                   self._missing)
        try:
            return self.n.request(client, request, max(self.timeout_s, PARAM_RESPONSE_S))
        finally:
            self.n.destroy_client(client)

    def names(self) -> list[str]:
        resp = self._call(ListParameters, 'list_parameters', ListParameters.Request())
        return sorted(resp.result.names)

    def get(self, names: list[str]) -> list[ParameterValue]:
        resp = self._call(GetParameters, 'get_parameters', GetParameters.Request(names=names))
        return list(resp.values)

    def set(self, name: str, value: ParameterValue) -> tuple[bool, str]:
        resp = self._call(SetParameters, 'set_parameters', SetParameters.Request(
            parameters=[Parameter(name=name, value=value)]))
        result = resp.results[0]
        return result.successful, result.reason

    def describe(self, names: list[str]) -> list[Any]:
        resp = self._call(DescribeParameters, 'describe_parameters',
                          DescribeParameters.Request(names=names))
        return list(resp.descriptors)



def to_python(value: ParameterValue) -> tuple[str, Any] | None:
    """``(kind, value)`` of a ParameterValue; None when it is not set."""
    kind = _TYPE_KIND.get(value.type)
    if kind is None:
        return None
    v = getattr(value, f'{kind}_value')
    if kind == 'byte_array':
        return kind, [b if isinstance(b, int) else int.from_bytes(b, 'little') for b in v]
    return kind, (list(v) if kind.endswith('_array') else v)


def to_parameter_value(kind: str, value: Any) -> ParameterValue:
    out = ParameterValue(type=_KIND_TYPE[kind])
    setattr(out, f'{kind}_value', value)
    return out


def param_list(n: Rus2Node, args: argparse.Namespace) -> int:
    if args.node:
        for name in _Params(n, args.node, args.timeout).names():
            print(f'  {name}')
        return 0
    n.spin_for(args.spin_time)
    code = 0
    for name, ns in sorted(n.get_node_names_and_namespaces(), key=lambda p: (p[1], p[0])):
        if is_hidden(name):
            continue
        node = full_node_name(ns, name)
        try:
            names = _Params(n, node, args.timeout).names()
        except CliError as exc:
            print(f'rus2: {exc}', file=sys.stderr)
            code = 1
            continue
        print(f'{node}:')
        for p in names:
            print(f'  {p}')
    return code


def param_get(n: Rus2Node, args: argparse.Namespace) -> int:
    params = _Params(n, args.node, args.timeout)
    got = params.get([args.name])
    value = to_python(got[0]) if got else None
    if value is None:
        raise CliError(f"parameter '{args.name}' is not set on {params.node} "
                       f'(rus2 param list {params.node} shows its parameters)')
    print(describe(*value))
    return 0


def param_set(n: Rus2Node, args: argparse.Namespace) -> int:
    params = _Params(n, args.node, args.timeout)
    ok, reason = params.set(args.name, to_parameter_value(*args.parsed_value))
    if not ok:
        print(f'Setting parameter failed: {reason or "(the node gave no reason)"}',
              file=sys.stderr)
        return 1
    print('Set parameter successful')
    return 0


def param_dump(n: Rus2Node, args: argparse.Namespace) -> int:
    params = _Params(n, args.node, args.timeout)
    names = params.names()
    got = params.get(names) if names else []
    out = {}
    for name, value in zip(names, got, strict=True):
        converted = to_python(value)
        if converted is not None:
            out[name] = converted[1]
    sys.stdout.write(param_file(params.node, out))
    return 0


def param_describe(n: Rus2Node, args: argparse.Namespace) -> int:
    params = _Params(n, args.node, args.timeout)
    descriptors = params.describe(args.names)
    if len(descriptors) != len(args.names):
        known = set(params.names())
        missing = [name for name in args.names if name not in known]
        raise CliError(f'no parameter {", ".join(missing) or ", ".join(args.names)} on '
                       f'{params.node} (rus2 param list {params.node} shows its parameters)')
    for d in descriptors:
        kind = _TYPE_KIND.get(d.type, 'not set')
        lines = [f'Parameter name: {d.name}', f'  Type: {kind}']
        if d.description:
            lines.append(f'  Description: {d.description}')
        lines.append('  Constraints:')
        if d.read_only:
            lines.append('    Read only: true')
        if d.dynamic_typing:
            lines.append('    Dynamic typing: true')
        for r in list(d.floating_point_range) + list(d.integer_range):
            lines += [f'    Min value: {r.from_value}', f'    Max value: {r.to_value}']
            if r.step:
                lines.append(f'    Step: {r.step}')
        if d.additional_constraints:
            lines.append(f'    Additional constraints: {d.additional_constraints}')
        print('\n'.join(lines))
    return 0


# ====================================================================== service
def service_list(n: Rus2Node, args: argparse.Namespace) -> int:
    n.spin_for(args.spin_time)
    services = [(name, types) for name, types in sorted(n.get_service_names_and_types())
                if args.include_hidden_services or not is_hidden(name)]
    if args.count_services:
        print(len(services))
        return 0
    for name, types in services:
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def service_call(n: Rus2Node, args: argparse.Namespace) -> int:
    srv = messages.interface_class(args.type, 'srv')
    request = srv.Request()
    messages.set_fields(request, args.request)
    service = n.service(args.service)

    def missing() -> str:
        return (f"service '{service}' not available within {args.timeout:g} s (rus2 service "
                'list shows the services there)')

    # A client of another type never matches the server: look at the graph's type first.
    start = time.monotonic()

    def types() -> list[str]:
        return dict(n.get_service_names_and_types()).get(service, [])

    n.spin_until(lambda: bool(types()), args.timeout)
    if types() and _srv_type_name(args.type) not in types():
        raise CliError(f"service '{service}' has type {', '.join(types())}, not {args.type}")
    client = n.client_for(srv, service, max(0.1, args.timeout - (time.monotonic() - start)),
                          missing)
    try:
        print('requester: making request: '
              + messages.message_to_yaml(request, flow_style=True).strip(), flush=True)
        response = n.request(client, request, args.response_timeout)
    finally:
        n.destroy_client(client)
    print('\nresponse:')
    sys.stdout.write(messages.message_to_yaml(response))
    return 0


COMMANDS: dict[str, Callable[[Rus2Node, argparse.Namespace], int]] = {
    'node_list': node_list, 'topic_list': topic_list, 'topic_info': topic_info,
    'topic_echo': topic_echo, 'topic_hz': topic_hz, 'param_list': param_list,
    'param_get': param_get, 'param_set': param_set, 'param_dump': param_dump,
    'param_describe': param_describe, 'service_list': service_list,
    'service_call': service_call,
}


def run(args: argparse.Namespace) -> int:
    """Run one parsed command on a fresh node; the exit code. :class:`CliError` propagates."""
    rclpy.init(args=[])        # rus2's arguments are not ROS arguments
    node = None
    try:
        node = Rus2Node()
        return COMMANDS[args.handler](node, args)
    except (KeyboardInterrupt, ExternalShutdownException):
        return EXIT_INTERRUPTED
    except RCLError:
        if rclpy.ok():
            raise
        return EXIT_INTERRUPTED
    finally:
        if node is not None:
            node.close()
        rclpy.try_shutdown()

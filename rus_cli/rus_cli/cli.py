"""``rus2``: the command line, the hand-over to a real ``ros2``, and the values checked before
any ROS starts (no ROS import here; :mod:`rus_cli.graph_node` is imported for a command).

    rus2 node list
    rus2 topic list -t | topic info safety/state -v | topic echo safety/state --once
    rus2 topic hz safety/state --duration 5
    rus2 param list|get|set|dump|describe /force_admittance ...
    rus2 service list -t | service call /fr5/enable std_srvs/srv/SetBool '{data: true}'

The words are ros2cli's, so a command works the same under ``ros2``. Where a ``ros2`` is on
PATH, ``rus2 ARGS`` runs ``ros2 ARGS`` instead, unless ``--no-defer`` is given or
``RUS2_NO_DEFER`` is set (to anything but ``0``).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from collections.abc import Callable, Mapping

from rus_cli.errors import CliError
from rus_cli.messages import DEFAULT_TRUNCATE, parse_mapping
from rus_cli.qos_choice import DURABILITIES, RELIABILITIES
from rus_cli.rate import DEFAULT_WINDOW
from rus_cli.values import parse_value

# Discovery wait of the list commands (ros2's --spin-time). Without a daemon every command is a
# new DDS participant; on a loaded 2-core machine the running nodes' answers reached it after
# 0-2.6 s (Fast DDS, localhost), so 2 s missed nodes about one run in three.
DEFAULT_SPIN_TIME_S = 3.0
DEFAULT_TIMEOUT_S = 5.0        # wait for a service (a node's parameter services) to appear
DEFAULT_RESPONSE_TIMEOUT_S = 30.0
NO_DEFER_FLAG = '--no-defer'
NO_DEFER_ENV = 'RUS2_NO_DEFER'


# ====================================================================== deferral to ros2
def ros2_to_defer_to(argv: list[str], environ: Mapping[str, str],
                     which: Callable[..., str | None] = shutil.which,
                     self_path: str | None = None) -> str | None:
    """The ``ros2`` executable to hand ``argv`` to, or None to run rus2's own commands.

    None when ``--no-defer`` is among the arguments, ``RUS2_NO_DEFER`` is set (not ``0``), no
    ``ros2`` is on ``environ['PATH']``, or that ``ros2`` is this program itself (a link).
    """
    if NO_DEFER_FLAG in argv or environ.get(NO_DEFER_ENV, '') not in ('', '0'):
        return None
    found = which('ros2', path=environ.get('PATH', os.defpath))
    if not found:
        return None
    if self_path and os.path.realpath(found) == os.path.realpath(self_path):
        return None
    return found


# ====================================================================== arguments
def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f'{text} must be > 0')
    return value


def _non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if value < 0.0:
        raise argparse.ArgumentTypeError(f'{text} must be >= 0')
    return value


def _int_at_least(low: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
        if value < low:
            raise argparse.ArgumentTypeError(f'{text} must be >= {low}')
        return value
    return parse


def _spin_time(p: argparse.ArgumentParser) -> None:
    p.add_argument('--spin-time', type=_non_negative_float, default=DEFAULT_SPIN_TIME_S,
                   metavar='S', help='seconds to wait for discovery (default %(default)g)')


def _timeout(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument('--timeout', type=_positive_float, default=DEFAULT_TIMEOUT_S, metavar='S',
                   help=f'seconds to wait for {what} to appear (default %(default)g)')


def _qos(p: argparse.ArgumentParser) -> None:
    p.add_argument('--qos-reliability', choices=RELIABILITIES,
                   help='default: what every publisher offers (reliable only if all do)')
    p.add_argument('--qos-durability', choices=DURABILITIES,
                   help='default: transient_local only if every publisher is')
    p.add_argument('--qos-depth', type=_int_at_least(1), default=10, metavar='N',
                   help='history depth (default %(default)d)')


def _verb(group, name: str, handler: str, help_: str) -> argparse.ArgumentParser:
    p = group.add_parser(name, help=help_, description=help_)
    p.set_defaults(handler=handler)
    return p


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog='rus2', description='The everyday ros2 commands for a graph without ros2cli '
        '(the same words as ros2).',
        epilog=f'Where a ros2 is on PATH, rus2 runs it with the same arguments; '
        f'{NO_DEFER_FLAG} or {NO_DEFER_ENV}=1 keeps rus2.')
    ap.add_argument(NO_DEFER_FLAG, action='store_true',
                    help="run rus2's own command even where a ros2 is on PATH")
    commands = ap.add_subparsers(dest='command', metavar='COMMAND', required=True)

    node = commands.add_parser('node', help='nodes').add_subparsers(
        dest='verb', metavar='VERB', required=True)
    p = _verb(node, 'list', 'node_list', 'list the nodes in the graph')
    p.add_argument('-a', '--all', action='store_true', help='hidden nodes too (rus2 itself)')
    p.add_argument('-c', '--count-nodes', action='store_true', help='only their number')
    _spin_time(p)

    topic = commands.add_parser('topic', help='topics').add_subparsers(
        dest='verb', metavar='VERB', required=True)
    p = _verb(topic, 'list', 'topic_list', 'list the topics in the graph')
    p.add_argument('-t', '--show-types', action='store_true', help='with their types')
    p.add_argument('-c', '--count-topics', action='store_true', help='only their number')
    p.add_argument('--include-hidden-topics', action='store_true')
    _spin_time(p)
    p = _verb(topic, 'info', 'topic_info', "a topic's type and its publisher and subscription "
              'counts')
    p.add_argument('topic')
    p.add_argument('-v', '--verbose', action='store_true',
                   help="each endpoint's node, GID and QoS")
    _spin_time(p)
    for verb, handler, help_ in (('echo', 'topic_echo', "print a topic's messages as YAML"),
                                 ('hz', 'topic_hz', "measure a topic's rate")):
        p = _verb(topic, verb, handler, help_)
        p.add_argument('topic')
        p.add_argument('type', nargs='?', metavar='TYPE',
                       help="the message type (default: the graph's); lets rus2 wait for a "
                       'topic that has no publisher yet')
        _spin_time(p)
        _qos(p)
    echo = topic.choices['echo']
    echo.add_argument('--once', action='store_true', help='print one message and exit')
    echo.add_argument('-n', '--count', type=_int_at_least(1), metavar='N',
                      help='print N messages and exit')
    echo.add_argument('--field', metavar='A.B', help='print only this field of each message')
    echo.add_argument('--timeout', type=_positive_float, metavar='S',
                      help='stop after S seconds (an error if --once / -n are not met)')
    echo.add_argument('--truncate-length', type=_int_at_least(1), default=DEFAULT_TRUNCATE,
                      metavar='N', help='cut strings and sequences longer than N '
                      '(default %(default)d)')
    echo.add_argument('--full-length', action='store_true', help='cut nothing')
    hz = topic.choices['hz']
    hz.add_argument('-w', '--window', type=_int_at_least(2), default=DEFAULT_WINDOW,
                    metavar='N', help='messages in the statistics window (default %(default)d)')
    hz.add_argument('--duration', type=_positive_float, metavar='S',
                    help='measure for S seconds, print the result and exit')
    hz.add_argument('-n', '--count', type=_int_at_least(2), metavar='N',
                    help='measure over N messages, print the result and exit')

    param = commands.add_parser('param', help="nodes' parameters").add_subparsers(
        dest='verb', metavar='VERB', required=True)
    p = _verb(param, 'list', 'param_list', "a node's parameter names (all nodes without NODE)")
    p.add_argument('node', nargs='?')
    _spin_time(p)
    _timeout(p, "the node's parameter services")
    p = _verb(param, 'get', 'param_get', "a parameter's value")
    p.add_argument('node')
    p.add_argument('name')
    _timeout(p, "the node's parameter services")
    p = _verb(param, 'set', 'param_set', 'set a parameter (VALUE is YAML: true, 2, 2.0, '
              'text, [1.0, 2.0]); exits 1 with the reason if the node refuses')
    p.add_argument('node')
    p.add_argument('name')
    p.add_argument('value')
    _timeout(p, "the node's parameter services")
    p = _verb(param, 'dump', 'param_dump', "a node's parameters as a parameter file "
              '(node: ros__parameters: ...)')
    p.add_argument('node')
    _timeout(p, "the node's parameter services")
    p = _verb(param, 'describe', 'param_describe', 'type, description, read-only flag and '
              'constraints of parameters')
    p.add_argument('node')
    p.add_argument('names', nargs='+', metavar='name')
    _timeout(p, "the node's parameter services")

    service = commands.add_parser('service', help='services').add_subparsers(
        dest='verb', metavar='VERB', required=True)
    p = _verb(service, 'list', 'service_list', 'list the services in the graph')
    p.add_argument('-t', '--show-types', action='store_true', help='with their types')
    p.add_argument('-c', '--count-services', action='store_true', help='only their number')
    p.add_argument('--include-hidden-services', action='store_true')
    _spin_time(p)
    p = _verb(service, 'call', 'service_call', 'call a service and print the response as '
              'YAML')
    p.add_argument('service')
    p.add_argument('type', metavar='TYPE', help='e.g. std_srvs/srv/Trigger')
    p.add_argument('values', nargs='?', default='', metavar='YAML',
                   help="the request's fields, e.g. '{data: true}'")
    _timeout(p, 'the service')
    p.add_argument('--response-timeout', type=_positive_float,
                   default=DEFAULT_RESPONSE_TIMEOUT_S, metavar='S',
                   help='seconds to wait for the response (default %(default)g)')
    return ap


def parse(argv: list[str]) -> argparse.Namespace:
    """Parse and check the command line; values given as YAML are read here, before any ROS.

    Exits 2 (argparse) on a malformed command line; raises :class:`CliError` on a bad value.
    """
    args = build_parser().parse_args([a for a in argv if a != NO_DEFER_FLAG])
    if args.handler == 'param_set':
        args.parsed_value = parse_value(args.value)
    elif args.handler == 'service_call':
        args.request = parse_mapping(args.values)
    elif args.handler == 'topic_echo':
        if args.once and args.count is not None:
            raise CliError('give --once or -n N, not both', 2)
        args.limit = 1 if args.once else args.count
        if args.full_length:
            args.truncate_length = None
    return args


def run(argv: list[str]) -> int:
    """rus2's own command; the exit code."""
    try:
        args = parse(argv)
        from rus_cli import graph_node  # ROS only for a command that talks to the graph

        return graph_node.run(args)
    except CliError as exc:
        print(f'rus2: {exc}', file=sys.stderr)
        return exc.code
    except BrokenPipeError:          # `rus2 topic echo x | head`
        try:
            sys.stdout = open(os.devnull, 'w')    # no second error when Python flushes at exit
        except OSError:
            pass
        return 0


def main(argv: list[str] | None = None) -> None:
    """Console script ``rus2``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros2 = ros2_to_defer_to(argv, os.environ, self_path=sys.argv[0])
    if ros2:
        print(f'rus2: a ros2 is installed ({ros2}); running `ros2 {" ".join(argv)}` '
              f"({NO_DEFER_FLAG} or {NO_DEFER_ENV}=1 runs rus2's own)", file=sys.stderr,
              flush=True)
        os.execvp(ros2, ['ros2', *argv])
    sys.exit(run(argv))

"""The Jazzy node ``main()`` (demo_nodes_py talker pattern), shared by every executable."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy._rclpy_pybind11 import RCLError, UnknownROSArgsError
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from rus_common.params import ConfigError
from rus_common.params_file import check_params_files, explain_init_error, node_fqn

EXIT_CONFIG_ERROR = 2


def _fatal(name: str, message: str) -> int:
    rclpy.logging.get_logger(name).fatal(f'invalid configuration: {message}')
    return EXIT_CONFIG_ERROR


def run(name: str, factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Init rclpy, build the node with ``factory``, spin until shutdown, clean up.

    Bad start-up configuration is one fatal log line and exit code 2, before the node is built
    where it can be told: arguments rcl refuses (a params file that is not YAML, a malformed
    ``-p``), a ``--params-file`` with no section for the node ``name`` after its remaps (empty,
    or another node's), and a :class:`ConfigError` from the node's constructor (a bad value,
    named). ``args`` are the command line (``sys.argv`` when None).
    """
    argv = sys.argv if args is None else args
    try:
        rclpy.init(args=args)
    except UnknownROSArgsError as exc:
        unknown = exc.args[0] if exc.args and isinstance(exc.args[0], list) else [str(exc)]
        return _fatal(name, f'unknown ROS argument(s): {" ".join(map(str, unknown))}')
    except RCLError as exc:
        return _fatal(name, explain_init_error(argv, str(exc)))
    node = None
    code = 0
    try:
        fqn = node_fqn(argv, name)
        check_params_files(argv, fqn)
        node = factory()
        if node.get_fully_qualified_name() != fqn:
            # The factory named its node otherwise: check the files against the node it built.
            check_params_files(argv, node.get_fully_qualified_name())
        rclpy.spin(node)
    except ConfigError as exc:
        code = _fatal(name, str(exc))
    except SystemExit as exc:
        # A node that ends with a verdict (a console, a demo) raises SystemExit in a callback.
        code = exc.code if isinstance(exc.code, int) else 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        # SIGTERM: rclpy's handler shuts the context down under a waiting executor.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def main_for(name: str, factory: Callable[[], Node]) -> Callable[[], None]:
    """Console-script entry point for a node factory."""
    def main(args: list[str] | None = None) -> None:
        sys.exit(run(name, factory, args))
    return main

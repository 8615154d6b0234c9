"""The Jazzy node ``main()`` (demo_nodes_py talker pattern), shared by every executable."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from rus_common.params import ConfigError

EXIT_CONFIG_ERROR = 2


def run(name: str, factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Init rclpy, build the node with ``factory``, spin until shutdown, clean up.

    A :class:`ConfigError` during construction is logged as fatal and returns exit code 2, so a
    bad parameter stops start-up with its name in the message.
    """
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = factory()
        rclpy.spin(node)
    except ConfigError as exc:
        rclpy.logging.get_logger(name).fatal(f'invalid configuration: {exc}')
        code = EXIT_CONFIG_ERROR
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

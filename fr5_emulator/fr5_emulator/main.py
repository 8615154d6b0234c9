"""Console script ``fr5_emulator``: the emulated FR5 controller standalone, on a kinematic arm.

Binds 127.0.0.1 unless ``--host`` says otherwise (binding to another interface must be explicit).
SIGINT/SIGTERM stop it cleanly. The bound ports are logged (port 0 picks a free one).
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from collections.abc import Sequence

from .arm import KinematicArm
from .controller import Fr5Controller
from .server import Fr5Emulator


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog='fr5_emulator', description=__doc__.splitlines()[0])
    ap.add_argument('--host', default='127.0.0.1', help='address to bind (default 127.0.0.1)')
    ap.add_argument('--rpc-port', type=int, default=20003, help='XML-RPC port')
    ap.add_argument('--state-port', type=int, default=20004, help='real-time state push port')
    ap.add_argument('--cmd-port', type=int, default=8080, help='text "instant command" port')
    ap.add_argument('--period-ms', type=int, default=8, help='state push period, 1-1000 ms')
    ap.add_argument('--log-level', default='INFO')
    args = ap.parse_args(argv)
    if not 1 <= args.period_ms <= 1000:
        ap.error('--period-ms must be 1-1000')
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(),
                        format='[%(levelname)s] [%(name)s]: %(message)s')
    log = logging.getLogger('fr5_emulator')
    stop = threading.Event()

    def on_signal(signum: int, _frame: object) -> None:
        log.info('signal %d: stopping', signum)
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    arm = KinematicArm()
    controller = Fr5Controller(arm, state_period_ms=args.period_ms)
    emulator = Fr5Emulator(controller, arm, host=args.host, rpc_port=args.rpc_port,
                           state_port=args.state_port, cmd_port=args.cmd_port)
    try:
        emulator.start()
    except OSError as exc:  # a BindError names the service, host and port
        log.fatal('%s', exc)
        return 1
    log.info('ready: rpc_port=%d state_port=%d cmd_port=%d period_ms=%d', emulator.rpc_port,
             emulator.state_port, emulator.cmd_port, args.period_ms)
    try:
        while not stop.wait(0.2):
            pass
    finally:
        emulator.stop()
    log.info('stopped')
    return 0


if __name__ == '__main__':
    sys.exit(main())

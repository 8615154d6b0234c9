"""The FR5 bridge's three services without a robot, for rus_cli's graph test.

    python service_stub.py        # node fr5_services_stub: fr5/tare, fr5/stop (Trigger),
                                  # fr5/enable (SetBool); answers at once, counts the calls

The real bridge needs the simulated controller (a MuJoCo world at 1 kHz); the services' types
and names are what ``rus2 service call`` is tested on, so this stub offers just those.
"""

from __future__ import annotations

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_srvs.srv import SetBool, Trigger


class ServiceStub(Node):

    def __init__(self) -> None:
        super().__init__('fr5_services_stub')
        self.calls = 0
        self.enabled = False
        self.create_service(Trigger, 'fr5/tare', self._tare)
        self.create_service(Trigger, 'fr5/stop', self._stop)
        self.create_service(SetBool, 'fr5/enable', self._enable)
        self.get_logger().info('serving fr5/tare, fr5/stop, fr5/enable')

    def _tare(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        self.calls += 1
        resp.success, resp.message = True, f'tared (call {self.calls})'
        return resp

    def _stop(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        self.calls += 1
        resp.success, resp.message = True, 'not servoing; motion stopped'
        return resp

    def _enable(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        self.calls += 1
        self.enabled = req.data
        resp.success, resp.message = True, f'enabled: {self.enabled}'
        return resp


def main() -> None:
    rclpy.init()
    node = None
    try:
        node = ServiceStub()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()

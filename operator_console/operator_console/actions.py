"""The operator's actions, offered on the Foxglove server only with ``allow_actions:=true``.

Each action is forwarded to the one service or parameter that exists for it, and nothing else:

===============================  ===========================================================
Foxglove service (JSON)          forwarded to
===============================  ===========================================================
``fr5/enable`` ``{"data": b}``   the bridge's ``fr5/enable`` (std_srvs/SetBool): true = reset
                                 and activate after an e-stop or stop, false = stop, disable
``fr5/stop`` ``{}``              the bridge's ``fr5/stop`` (std_srvs/Trigger)
``fr5/tare`` ``{}``              the bridge's ``fr5/tare`` (std_srvs/Trigger; the bridge
                                 refuses it while servoing)
``force_admittance/set``         ``force_admittance``'s parameters ``force_target_n`` and/or
``{"force_target_n": f,``        ``enabled`` (rcl_interfaces SetParameters; the node's schema
``"enabled": b}``                validates, so a refused value comes back with its reason)
===============================  ===========================================================

Every request and its outcome is logged (the node's log, and ``operator/actions`` in the rerun
recording). The console never commands motion itself.
"""

from __future__ import annotations

import json
import threading
from typing import Any

import rerun as rr
from foxglove import Schema
from foxglove.websocket import MessageSchema, Service, ServiceRequest, ServiceSchema
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from std_srvs.srv import SetBool, Trigger

from operator_console.scene import Scene
from rus_common.params import parameter_messages


def _json_schema(name: str, properties: dict[str, str]) -> MessageSchema:
    doc = {'type': 'object', 'properties': {k: {'type': v} for k, v in properties.items()}}
    return MessageSchema(encoding='json', schema=Schema(name=name, encoding='jsonschema',
                                                        data=json.dumps(doc).encode()))


class ActionError(RuntimeError):
    """A request the console refuses or that its service did not answer."""


class OperatorActions:

    def __init__(self, node: Node, scene: Scene, timeout_s: float) -> None:
        self.node, self.scene, self.timeout_s = node, scene, timeout_s
        self._enable = node.create_client(SetBool, 'fr5/enable')
        self._stop = node.create_client(Trigger, 'fr5/stop')
        self._tare = node.create_client(Trigger, 'fr5/tare')
        self._params = node.create_client(SetParameters, 'force_admittance/set_parameters')
        self.log: list[dict[str, Any]] = []

    # --- the ROS side ---------------------------------------------------------------------------
    def _call(self, client: Any, request: Any) -> Any:
        if not client.wait_for_service(timeout_sec=self.timeout_s):
            raise ActionError(f'{client.srv_name} is not available')
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        if not done.wait(self.timeout_s):
            client.remove_pending_request(future)
            raise ActionError(f'{client.srv_name} did not answer in {self.timeout_s:g} s')
        return future.result()

    def enable(self, data: bool) -> dict[str, Any]:
        r = self._call(self._enable, SetBool.Request(data=bool(data)))
        return {'success': r.success, 'message': r.message}

    def stop(self) -> dict[str, Any]:
        r = self._call(self._stop, Trigger.Request())
        return {'success': r.success, 'message': r.message}

    def tare(self) -> dict[str, Any]:
        r = self._call(self._tare, Trigger.Request())
        return {'success': r.success, 'message': r.message}

    def set_admittance(self, force_target_n: float | None = None,
                       enabled: bool | None = None) -> dict[str, Any]:
        params = parameter_messages({
            'force_target_n': None if force_target_n is None else float(force_target_n),
            'enabled': None if enabled is None else bool(enabled)})
        if not params:
            raise ActionError('force_admittance/set: give force_target_n and/or enabled')
        r = self._call(self._params, SetParameters.Request(parameters=params))
        results = [{'successful': x.successful, 'reason': x.reason} for x in r.results]
        return {'success': all(x['successful'] for x in results), 'results': results}

    def run(self, name: str, request: dict[str, Any], client: str = '') -> dict[str, Any]:
        """Run one action by name; log the request and the outcome."""
        actions = {
            'fr5/enable': lambda: self.enable(_boolean(request, 'data')),
            'fr5/stop': self.stop,
            'fr5/tare': self.tare,
            'force_admittance/set': lambda: self.set_admittance(
                _number(request, 'force_target_n'), _optional_bool(request, 'enabled')),
        }
        try:
            if name not in actions:
                raise ActionError(f'no action {name!r}')
            outcome = actions[name]()
        except (ActionError, ValueError) as exc:
            outcome = {'success': False, 'message': str(exc)}
        entry = {'action': name, 'request': request, 'client': client, 'outcome': outcome}
        self.log.append(entry)
        text = f'operator action {name} {json.dumps(request)} from {client or "?"}: ' \
               f'{json.dumps(outcome)}'
        # rclpy fixes a call site's severity: one call per level.
        if outcome.get('success'):
            self.node.get_logger().info(text)
        else:
            self.node.get_logger().warn(text)
        self.scene.rec.log('operator/actions', rr.TextLog(
            text, level='INFO' if outcome.get('success') else 'WARN'))
        return outcome

    # --- the Foxglove side ----------------------------------------------------------------------
    def foxglove_services(self) -> list[Service]:
        response = _json_schema('operator_console/ActionResult', {'success': 'boolean',
                                                                  'message': 'string'})
        specs = {
            'fr5/enable': ('std_srvs/srv/SetBool', {'data': 'boolean'}),
            'fr5/stop': ('std_srvs/srv/Trigger', {}),
            'fr5/tare': ('std_srvs/srv/Trigger', {}),
            'force_admittance/set': ('operator_console/SetAdmittance',
                                     {'force_target_n': 'number', 'enabled': 'boolean'}),
        }
        return [Service(name, schema=ServiceSchema(
                    srv, request=_json_schema(f'{srv}_Request', props), response=response),
                    handler=self._handler(name))
                for name, (srv, props) in specs.items()]

    def _handler(self, name: str):
        def handle(req: ServiceRequest) -> bytes:
            try:
                request = json.loads(bytes(req.payload) or b'{}')
                if not isinstance(request, dict):
                    raise ValueError('the request must be a JSON object')
            except ValueError as exc:
                request, outcome = {}, {'success': False, 'message': f'bad request: {exc}'}
                self.node.get_logger().warn(f'operator action {name}: {outcome["message"]}')
                return json.dumps(outcome).encode()
            return json.dumps(self.run(name, request, f'foxglove client {req.client_id}')).encode()
        return handle


def _boolean(request: dict[str, Any], key: str) -> bool:
    value = request.get(key)
    if not isinstance(value, bool):
        raise ValueError(f'{key} must be true or false, got {value!r}')
    return value


def _optional_bool(request: dict[str, Any], key: str) -> bool | None:
    return None if request.get(key) is None else _boolean(request, key)


def _number(request: dict[str, Any], key: str) -> float | None:
    value = request.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f'{key} must be a number, got {value!r}')
    return float(value)

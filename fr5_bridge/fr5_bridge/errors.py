"""Typed failures of the controller's XML-RPC channel (port 20003). Pure: no sockets here.

:class:`ControllerRpcError` is the base the bridge catches; the subclasses say what the failure
means for the session (see :func:`link_in_doubt`):

- :class:`RpcTimeout`: no reply in time; whether the controller executed the call is unknown;
- :class:`RpcLinkError`: the connection could not be made or broke (``refused``: nothing listens
  on the port, the controller's software is down);
- :class:`RpcFault`: an XML-RPC fault (-506 unknown method, -502 wrong argument count/format);
- :class:`RpcCallError`: the call ran and returned a non-zero error code (14, 99, 112, ...).

(The emulator has its own, unrelated ``fr5_emulator.controller.RpcError``: the fault it raises.)
"""

from __future__ import annotations

FAULT_UNKNOWN_METHOD = -506
FAULT_ARG_COUNT = -502            # wrong argument count/format: an older firmware's signature


class ControllerRpcError(Exception):
    """Base of every XML-RPC failure talking to the controller; ``method`` names the call."""

    def __init__(self, method: str, message: str) -> None:
        self.method = method
        super().__init__(f'{method}: {message}')


class RpcTimeout(ControllerRpcError):
    """No reply within the socket timeout. Whether the controller executed the call is unknown."""

    def __init__(self, method: str, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        super().__init__(method, f'no reply within {timeout_s:g} s')


class RpcLinkError(ControllerRpcError):
    """The connection could not be made or broke (refused, reset, malformed HTTP), or the reply
    could not be read (not XML-RPC, a fault without an int code, larger than the bridge reads).

    ``refused``: the host answered but nothing listens on the port (ECONNREFUSED).
    """

    def __init__(self, method: str, message: str, *, refused: bool = False) -> None:
        self.refused = refused
        super().__init__(method, message)


class RpcFault(ControllerRpcError):
    """An XML-RPC fault from the controller (-506 unknown method, -502 bad arguments, ...)."""

    def __init__(self, method: str, code: int, message: str) -> None:
        self.code = code
        self.fault_message = message
        super().__init__(method, f'fault {code}: {message}')


class RpcCallError(ControllerRpcError):
    """The call returned a non-zero error code (e.g. 14 execution failed, 99 safety stop)."""

    def __init__(self, method: str, code: int) -> None:
        self.code = code
        super().__init__(method, f'returned error code {code}')


def link_in_doubt(exc: ControllerRpcError) -> bool:
    """Whether the failure puts the channel itself in doubt (a timeout or a broken connection),
    as opposed to an answer the controller gave (a fault or an error code)."""
    return not isinstance(exc, (RpcCallError, RpcFault))


def wants_older_form(exc: ControllerRpcError) -> bool:
    """Whether a call refused this way should be retried in the older firmware's form."""
    return isinstance(exc, RpcFault) and exc.code == FAULT_ARG_COUNT

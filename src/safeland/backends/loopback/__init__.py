"""Loopback engines on 127.0.0.1 that answer from the built-in simulator's state.

:class:`LoopbackUnrealCV` speaks UnrealCV's framing and commands, :class:`LoopbackAirSim`
AirSim's msgpack-rpc calls. They let the engine backends run whole episodes over real sockets
without an engine (tests, and a smoke test of a user's setup:
``python -m safeland.backends.loopback.unrealcv_server --port 9000``), and they can inject
faults (closed connections, late or garbage replies, a silent handshake). Each stops itself
after ``lifetime`` seconds. Imported lazily: the AirSim server needs ``msgpack``.
"""

from __future__ import annotations

from typing import Any

__all__ = ["Fault", "LoopbackAirSim", "LoopbackUnrealCV"]

_WHERE = {
    "Fault": "safeland.backends.loopback.faults",
    "LoopbackAirSim": "safeland.backends.loopback.airsim_server",
    "LoopbackUnrealCV": "safeland.backends.loopback.unrealcv_server",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

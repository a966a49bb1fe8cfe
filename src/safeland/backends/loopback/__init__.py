"""Loopback engines on 127.0.0.1 that answer from the built-in simulator's state.

:class:`LoopbackUnrealCV` speaks UnrealCV's framing and commands, :class:`LoopbackAirSim`
AirSim's msgpack-rpc calls. They let the engine backends run whole episodes over real sockets
without an engine (tests, and a smoke test of a user's setup:
``python -m safeland.backends.loopback.unrealcv_server --port 9000``), and they can inject
faults (closed connections, late or garbage replies, a silent handshake). Each stops itself
after ``lifetime`` seconds.
"""


from safeland.backends.loopback.faults import Fault
from safeland.backends.loopback.unrealcv_server import LoopbackUnrealCV

__all__ = ["Fault", "LoopbackAirSim", "LoopbackUnrealCV"]

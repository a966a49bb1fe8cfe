"""Simulator backends behind one interface: the built-in simulator, and engine bridges.

``LandingEnv(backend=...)`` takes ``"builtin"`` (default), ``"unrealcv"`` or ``"airsim"``
(:mod:`safeland.backends.registry`); the engine bridges are imported only when used.
"""

from safeland.backends.base import Backend
from safeland.backends.builtin import BuiltinBackend

__all__ = ["Backend", "BuiltinBackend"]

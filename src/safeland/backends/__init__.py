"""Simulator backends behind one interface: the built-in simulator, and engine bridges."""

from safeland.backends.base import Backend
from safeland.backends.builtin import BuiltinBackend

__all__ = ["Backend", "BuiltinBackend"]

"""Fault injection for the loopback servers."""

from __future__ import annotations

import threading
from dataclasses import dataclass

__all__ = ["Fault", "FaultPlan", "FAULT_KINDS"]

FAULT_KINDS = ("close", "delay", "bad_magic", "truncate", "garbage", "duplicate")
"""``close``: drop the connection instead of replying; ``delay``: do the command, then reply
after ``delay`` seconds; ``bad_magic``: a frame with a wrong magic number (UnrealCV);
``truncate``: an image cut to half its bytes; ``garbage``: bytes that are no valid message;
``duplicate``: the reply sent twice, so a stale copy waits in the socket (UnrealCV)."""


@dataclass
class Fault:
    """Misbehave on requests whose command (or RPC method) contains ``match``.

    The first ``skip`` matching requests are answered normally, the next ``times`` get the fault.
    """

    kind: str
    match: str = ""
    skip: int = 0
    times: int = 1
    delay: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"Fault.kind must be one of {FAULT_KINDS}, got {self.kind!r}")


class FaultPlan:
    """Thread-safe bookkeeping of which request gets which fault."""

    def __init__(self, faults: list[Fault] | None):
        self.faults = list(faults or [])
        self._seen = [0] * len(self.faults)
        self._lock = threading.Lock()
        self.fired: list[tuple[str, str]] = []
        """(kind, command) of every fault injected, in order."""

    def pick(self, command: str) -> Fault | None:
        with self._lock:
            for k, fault in enumerate(self.faults):
                if fault.match in command:
                    self._seen[k] += 1
                    n = self._seen[k] - fault.skip
                    if 1 <= n <= fault.times:
                        self.fired.append((fault.kind, command))
                        return fault
            return None

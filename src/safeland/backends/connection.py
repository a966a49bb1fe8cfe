"""Bounded re-dialling for engine connections: errors that name the endpoint, backoff."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["BackendConnectionError", "backoff_delays", "with_retries"]

_T = TypeVar("_T")


class BackendConnectionError(ConnectionError):
    """An engine did not answer usefully within the configured attempts.

    The message names the backend, the host and the port, what was asked and the last failure.
    """

    def __init__(self, backend: str, host: str, port: int, message: str):
        self.backend, self.host, self.port = backend, host, port
        super().__init__(f"{backend} backend at {host}:{port}: {message}")


def backoff_delays(attempts: int, base: float, cap: float) -> list[float]:
    """Seconds to wait before each retry of ``attempts`` tries: ``base * 2**i``, capped.

    ``attempts`` tries have ``attempts - 1`` waits between them.
    """
    if attempts < 1:
        raise ValueError(f"attempts must be an integer >= 1, got {attempts!r}")
    return [min(base * 2.0**i, cap) for i in range(attempts - 1)]


def with_retries(
    try_once: Callable[[], _T],
    options: Any,
    *,
    what: str,
    retry_on: type[BaseException] | tuple[type[BaseException], ...],
    drop: Callable[[], None],
    failures: list[str],
    error: Callable[[str], BaseException],
    fatal: type[BaseException] | tuple[type[BaseException], ...] = (),
) -> _T:
    """``try_once()``, tried up to ``options.attempts`` times with :func:`backoff_delays`
    (``options.backoff``, ``options.backoff_max``) between tries.

    A ``fatal`` exception propagates at once. After a ``retry_on`` one the connection is
    dropped (``drop()``) and ``"<what>: <Type>: <message>"`` appended to ``failures``; when
    every try failed, ``error("<Type>: <message>")`` of the last failure is raised.
    """
    delays = backoff_delays(options.attempts, options.backoff, options.backoff_max)
    last = ""
    for attempt in range(options.attempts):
        if attempt:
            time.sleep(delays[attempt - 1])
        try:
            return try_once()
        except fatal:
            raise
        except retry_on as exc:
            last = f"{type(exc).__name__}: {exc}"
            failures.append(f"{what}: {last}")
            drop()
    raise error(last)

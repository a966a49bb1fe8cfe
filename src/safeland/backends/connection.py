"""Bounded re-dialling for engine connections: errors that name the endpoint, backoff."""

from __future__ import annotations

__all__ = ["BackendConnectionError", "backoff_delays"]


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

"""Bounded retries of engine connections: backoff, the failure log and the final error."""

from types import SimpleNamespace

import pytest

from safeland.backends import connection
from safeland.backends.connection import BackendConnectionError, backoff_delays, with_retries

OPTIONS = SimpleNamespace(attempts=3, backoff=0.25, backoff_max=0.4)


def test_backoff_delays_double_up_to_the_cap():
    assert backoff_delays(4, 0.25, 0.6) == [0.25, 0.5, 0.6]
    assert backoff_delays(1, 0.25, 0.6) == []
    with pytest.raises(ValueError, match="attempts must be an integer >= 1, got 0"):
        backoff_delays(0, 0.25, 0.6)


class _Flaky:
    """Fails with ``errors`` in turn, then answers 42."""

    def __init__(self, *errors: BaseException):
        self.errors, self.calls, self.drops = list(errors), 0, 0

    def __call__(self) -> int:
        self.calls += 1
        if self.errors:
            raise self.errors.pop(0)
        return 42

    def drop(self) -> None:
        self.drops += 1


def _run(flaky: _Flaky, failures: list[str], **kwargs):
    return with_retries(
        flaky,
        OPTIONS,
        what="vget x",
        retry_on=(OSError, ValueError),
        drop=flaky.drop,
        failures=failures,
        error=lambda last: BackendConnectionError("unrealcv", "h", 1, f"gave up; last: {last}"),
        **kwargs,
    )


def test_retries_after_backoff_dropping_the_connection_each_time(monkeypatch):
    slept: list[float] = []
    monkeypatch.setattr(connection.time, "sleep", slept.append)
    flaky, failures = _Flaky(OSError("refused"), ValueError("junk")), []
    assert _run(flaky, failures) == 42
    assert (flaky.calls, flaky.drops, slept) == (3, 2, [0.25, 0.4])
    assert failures == ["vget x: OSError: refused", "vget x: ValueError: junk"]


def test_gives_up_with_the_last_failure(monkeypatch):
    monkeypatch.setattr(connection.time, "sleep", lambda s: None)
    flaky, failures = _Flaky(OSError("a"), OSError("b"), TimeoutError("c")), []
    with pytest.raises(BackendConnectionError, match=r"^unrealcv backend at h:1: gave up; "
                       r"last: TimeoutError: c$"):  # fmt: skip
        _run(flaky, failures)
    assert (flaky.calls, flaky.drops, len(failures)) == (3, 3, 3)


def test_fatal_and_other_errors_propagate_at_once():
    flaky, failures = _Flaky(KeyError("k")), []
    with pytest.raises(KeyError):
        _run(flaky, failures)
    flaky = _Flaky(FileNotFoundError("f"))
    with pytest.raises(FileNotFoundError):  # an OSError, but fatal
        _run(flaky, failures, fatal=FileNotFoundError)
    assert (flaky.calls, flaky.drops, failures) == (1, 0, [])

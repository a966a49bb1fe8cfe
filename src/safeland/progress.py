"""One progress display for every long job that is not a training run (those use
Stable-Baselines3's tqdm callback): tqdm when installed (the ``sb3`` extra), else a single
updating line on stderr. It imports nothing of safeland, so every layer may use it."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress", "log_line"]


def log_line(message: str) -> None:
    """``message`` on stderr behind the wall-clock time, ``[HH:MM:SS] message``: the
    progress of a study's steps, each too long for a bar of its own."""
    print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


class Progress:
    """A bar over ``total`` items of ``unit`` (``episode``, ``scene``), shown when
    ``enabled``; :meth:`update` adds done items, :meth:`close` ends the line."""

    def __init__(self, total: int, desc: str, enabled: bool, unit: str = "episode"):
        self.total, self.desc, self.unit, self.done, self.bar = total, desc, unit, 0, None
        self.enabled = enabled
        if not enabled:
            return
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return
        self.bar = tqdm(total=total, desc=desc, unit=unit, leave=False)

    def update(self, k: int) -> None:
        if not self.enabled or k == 0:
            return
        self.done += k
        if self.bar is not None:
            self.bar.update(k)
        else:
            print(f"\r{self.desc}: {self.done}/{self.total} {self.unit}s", end="", file=sys.stderr)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            print(file=sys.stderr)

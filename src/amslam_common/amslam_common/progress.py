"""A tiny text progress bar on stderr (no dependency)."""

from __future__ import annotations

import sys
import time
from typing import Protocol


class TextSink(Protocol):
    """Where a progress bar draws (a text stream: sys.stderr, a file, :class:`NullStream`)."""

    def write(self, text: str, /) -> int: ...

    def flush(self) -> None: ...


class Progress:
    """``label [#####-----]  52%  520/1000  1m03s<0m58s  loss 0.213`` redrawn in place."""

    def __init__(self, total: int, label: str = '', width: int = 24,
                 stream: TextSink | None = None, min_interval_s: float = 0.25) -> None:
        self.total, self.label, self.width = max(total, 1), label, width
        self.stream = stream if stream is not None else sys.stderr
        self.min_interval_s = min_interval_s
        self.done = 0
        self.start = time.monotonic()
        self._last_draw = 0.0
        self.postfix = ''
        self._clear = '\x1b[K' if getattr(self.stream, 'isatty', lambda: False)() else ''

    @staticmethod
    def _clock(seconds: float) -> str:
        seconds = int(max(seconds, 0))
        return f'{seconds // 60}m{seconds % 60:02d}s'

    def line(self) -> str:
        frac = min(self.done / self.total, 1.0)
        filled = round(frac * self.width)
        elapsed = time.monotonic() - self.start
        eta = elapsed / frac - elapsed if frac > 0 else 0.0
        bar = '#' * filled + '-' * (self.width - filled)
        return (f'{self.label} [{bar}] {frac * 100:3.0f}% {self.done}/{self.total} '
                f'{self._clock(elapsed)}<{self._clock(eta)} {self.postfix}').rstrip()

    def update(self, n: int = 1, postfix: str | None = None) -> None:
        self.done += n
        if postfix is not None:
            self.postfix = postfix
        now = time.monotonic()
        if now - self._last_draw >= self.min_interval_s or self.done >= self.total:
            self._last_draw = now
            self.stream.write('\r' + self.line() + self._clear)
            self.stream.flush()

    def close(self, message: str | None = None) -> None:
        self.stream.write('\r' + self.line() + self._clear + '\n')
        if message:
            self.stream.write(message + '\n')
        self.stream.flush()


class NullStream:
    """A text stream that discards everything (a quiet Progress)."""

    def write(self, _text: str) -> int:
        return 0

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False

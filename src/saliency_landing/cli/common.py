"""What every command shares: one-line argument errors, value types, output folders, signals."""

from __future__ import annotations

import argparse
import contextlib
import math
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import NoReturn

from ..errors import SaliencyLandingError


class UsageError(SaliencyLandingError, ValueError):
    """A bad command-line value."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line naming the value, with exit code 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``PROG: error: MESSAGE (see PROG --help)`` on stderr and exit with 2."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def integer(text: str) -> int:
    """An integer option (its range is checked where it is used)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def nonnegative_int(text: str) -> int:
    """An integer option >= 0."""
    value = integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def finite_float(text: str) -> float:
    """A finite number option (its sign is checked where it is used)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def positive_float(text: str) -> float:
    """A finite number option > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def nonnegative_float(text: str) -> float:
    """A finite number option >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def make_out(path: str | Path) -> Path:
    """The output folder ``path``, created if needed; :class:`UsageError` if it cannot be."""
    out_dir = Path(path)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(
            f"--out {str(out_dir)!r}: cannot create the folder ({exc.strerror})"
        ) from None
    return out_dir


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived (a batch scheduler's stop, ``timeout``, ``kill``): the command ends
    as on Ctrl-C, its workers ended and its finished missions kept."""


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Raise :class:`Terminated` in the main thread on SIGTERM while the block runs.

    Without this, SIGTERM ends the parent at once and leaves its pool's worker processes
    running missions nobody collects. SIGINT is left as it is: a job started in the
    background inherits it ignored, on purpose, so that Ctrl-C in the terminal spares it.
    """

    def handler(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second one must not cut the cleanup
        raise Terminated

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: signals cannot be handled here
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def exit_code(exc: KeyboardInterrupt) -> int:
    """128 + the signal's number, as a shell reports a process the signal ended: 130 for
    Ctrl-C (SIGINT), 143 for :class:`Terminated` (SIGTERM)."""
    return 128 + (signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT)


def how(exc: KeyboardInterrupt) -> str:
    """``"terminated"`` or ``"interrupted"``, for the message that ends the command."""
    return "terminated" if isinstance(exc, Terminated) else "interrupted"

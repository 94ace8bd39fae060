"""``COMMAND_LONG`` with its ``COMMAND_ACK`` checked: retries, and a typed failure.

A command is sent up to ``attempts`` times, ``confirmation`` counting the retransmissions
(MAVLink command protocol); each attempt waits ``ack_timeout_s`` for an ack of the same
command. ``MAV_RESULT_ACCEPTED`` succeeds; ``IN_PROGRESS`` extends the wait to
``in_progress_timeout_s``; ``TEMPORARILY_REJECTED`` is retried; any other result, or no ack
after the last attempt, raises :class:`CommandFailed` with the command, result and attempts.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ...errors import SaliencyLandingError


class MavCmd(enum.IntEnum):
    """The MAV_CMD numbers the adapter sends."""

    NAV_LAND = 21
    NAV_TAKEOFF = 22
    DO_SET_MODE = 176
    DO_CHANGE_SPEED = 178
    COMPONENT_ARM_DISARM = 400
    SET_MESSAGE_INTERVAL = 511


class MavResult(enum.IntEnum):
    """``COMMAND_ACK.result`` values (MAV_RESULT)."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5
    CANCELLED = 6


def _command_name(command: int) -> str:
    try:
        return f"MAV_CMD_{MavCmd(command).name}"
    except ValueError:
        return f"MAV_CMD {command}"


def _result_name(result: int | None) -> str:
    if result is None:
        return "no ack"
    try:
        return f"MAV_RESULT_{MavResult(result).name}"
    except ValueError:
        return f"MAV_RESULT {result}"


@dataclass(frozen=True)
class CommandResult:
    """An accepted command: which, after how many attempts."""

    command: int
    attempts: int


class CommandFailed(SaliencyLandingError):
    """A command the vehicle refused or never acknowledged."""

    def __init__(self, command: int, result: int | None, attempts: int, detail: str = ""):
        self.command = command
        self.result = result  #: the last MAV_RESULT, None when no ack came
        self.attempts = attempts
        text = f"{_command_name(command)} failed: {_result_name(result)} after {attempts} attempt"
        text += "s" if attempts != 1 else ""
        super().__init__(text + (f" ({detail})" if detail else ""))


@dataclass(frozen=True)
class AckPolicy:
    """How long to wait for acks and how often to try."""

    ack_timeout_s: float = 0.5
    attempts: int = 3
    in_progress_timeout_s: float = 5.0


def run_command(
    send: Callable[[int], None],
    next_ack: Callable[[float], Any],
    clock: Callable[[], float],
    command: int,
    policy: AckPolicy,
) -> CommandResult:
    """Send ``command`` (``send(confirmation)``) until accepted, or raise CommandFailed.

    ``next_ack(deadline_s)`` returns the next ``COMMAND_ACK`` for ``command`` arriving before
    the local time ``deadline_s``, or None; it keeps the link serviced while it waits.
    """
    result: int | None = None
    for attempt in range(policy.attempts):
        send(attempt)
        deadline = clock() + policy.ack_timeout_s
        while True:
            ack = next_ack(deadline)
            if ack is None:
                break
            result = int(ack.result)
            if result == MavResult.ACCEPTED:
                return CommandResult(command, attempt + 1)
            if result == MavResult.IN_PROGRESS:
                deadline = clock() + policy.in_progress_timeout_s
                continue
            if result == MavResult.TEMPORARILY_REJECTED:
                break
            raise CommandFailed(command, result, attempt + 1)
    raise CommandFailed(command, result, policy.attempts)

"""The mission's phases, their sub-states, and what one control step returns.

Phases::

    TAKEOFF_LEARN -> TRANSIT -> TASK -> RETURN -> LOCAL_SEARCH <-> GLOBAL_SEARCH
                                                   |    ^
                                                   v    | rejected (eq. 15)
                                                 CLOSE_IN -> PREP_DESCENT
                                                               -> ASSISTED_LANDING -> LANDED
    any search phase -> ABORT (time or battery budget, or search exhausted)
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

from ..interfaces.ports import AutopilotCommand, Message
from ..perception.helipad import HelipadDetection
from ..perception.objects import SalientObject
from ..perception.saliency import SaliencyMaps
from ..perception.tracking import TrackResult


class Phase(enum.Enum):
    """The controller's states."""

    TAKEOFF_LEARN = "takeoff_learn"
    TRANSIT = "transit"
    TASK = "task"
    RETURN = "return"
    GLOBAL_SEARCH = "global_search"
    LOCAL_SEARCH = "local_search"
    CLOSE_IN = "close_in"
    PREP_DESCENT = "prep_descent"
    ASSISTED_LANDING = "assisted_landing"
    LANDED = "landed"
    ABORT = "abort"


TERMINAL_PHASES = frozenset({Phase.LANDED, Phase.ABORT})
#: phases at the search altitude whose frames teach the glint's radius (GlintZone)
GLINT_LEARN_PHASES = frozenset(
    {Phase.TRANSIT, Phase.TASK, Phase.RETURN, Phase.GLOBAL_SEARCH, Phase.LOCAL_SEARCH}
)
#: phases the time and battery budget governs: every flight phase away from the pad (the
#: takeoff, over home, and the landing, over the deck, are not cut short)
BUDGET_PHASES = frozenset(
    {
        Phase.TRANSIT,
        Phase.TASK,
        Phase.RETURN,
        Phase.GLOBAL_SEARCH,
        Phase.LOCAL_SEARCH,
        Phase.CLOSE_IN,
    }
)
#: the landing's phases: the budget cuts them short only below the reserve (check_budget)
LANDING_PHASES = frozenset({Phase.PREP_DESCENT, Phase.ASSISTED_LANDING})


class LearnStep(enum.Enum):
    """What guides the appearance learning during takeoff (Sec. III)."""

    DETECTOR = "detector"  #: the moment detector found the helipad in this frame
    CAMSHIFT = "camshift"  #: CamShift follows the box the detector last gave


class CloseInStep(enum.Enum):
    """The close-in's steps (Sec. V): fly to the candidate, find it, descend in two phases."""

    GOTO = "goto"  #: fly to the candidate at a_h, looking for it on the way
    ACQUIRE = "acquire"  #: find the candidate in the image to start CamShift on it
    PHASE1 = "phase1"  #: CamShift guides the descent to a_m
    PHASE2 = "phase2"  #: the moment detector guides the descent to a_l (Sec. V-C)
    CLIMB = "climb"  #: rejected: climb back to a_h, then the next candidate


class HopState(enum.Enum):
    """A flight at a_h inside the local search, before the site's frames."""

    FLYING = "flying"  #: a confirmation hop or the datum look
    SWEEPING = "sweeping"  #: a glint sweep of the cell
    DONE = "done"  #: no (further) hop at this vantage point


SubState = LearnStep | CloseInStep


@dataclass(frozen=True)
class Transition:
    """One state change, with its reason."""

    time_s: float
    source: Phase
    target: Phase
    reason: str
    data: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The ``events.jsonl`` fields: time (ms), from, to, reason and the extra data."""
        return {
            "time_s": round(self.time_s, 3),
            "from": self.source.value,
            "to": self.target.value,
            "reason": self.reason,
            **self.data,
        }


@dataclass
class PerceptionDebug:
    """What perception computed on this step's frame (for figures and the detector's statistics)."""

    maps: SaliencyMaps | None = None
    track: TrackResult | None = None
    detection: HelipadDetection | None = None
    detector_ran: bool = False
    objects: list[SalientObject] = field(default_factory=list)
    learned: bool = False


@dataclass
class ControllerOutput:
    """One control step's results."""

    command: AutopilotCommand
    messages: list[Message]
    transitions: list[Transition]
    events: list[dict[str, Any]]
    perception: PerceptionDebug

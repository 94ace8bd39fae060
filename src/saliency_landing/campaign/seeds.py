"""Seeds of a campaign's missions and of their scenario variations."""

from __future__ import annotations

import numpy as np

from ..config import check

#: Missions a campaign may index: ``first_index + missions`` is at most this.
MAX_MISSIONS = 1_000_000
#: Campaign seeds are integers in [0, MAX_SEED].
MAX_SEED = 2**63 - 1


def check_seed(seed: object) -> None:
    """:class:`ConfigError` unless ``seed`` is an integer in [0, MAX_SEED]."""
    ok = isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0
    check(ok, "seed", seed, "must be an integer >= 0")
    check(seed <= MAX_SEED, "seed", seed, f"must be <= {MAX_SEED}")


def mission_seeds(seed: int, count: int, *, start: int = 0) -> list[int]:
    """Integer seeds of missions ``start .. start+count-1`` of a campaign with seed ``seed``.

    Mission ``i``'s seed is the first 32-bit word of ``SeedSequence(seed).spawn(start+count)[i]``,
    so a longer campaign with the same seed begins with the same missions.
    """
    check_seed(seed)
    check(
        isinstance(start, int) and isinstance(count, int) and 0 <= start <= start + count,
        "missions",
        count,
        "must be >= 0",
    )
    check(start + count <= MAX_MISSIONS, "missions", start + count, f"must be <= {MAX_MISSIONS}")
    children = np.random.SeedSequence(seed).spawn(start + count)[start:]
    return [int(c.generate_state(1, np.uint32)[0]) for c in children]


def variation_rng(mission_seed: int) -> np.random.Generator:
    """The generator a mission's scenario variation is drawn from.

    It is the first child of ``SeedSequence(mission_seed)``: independent of the stream the
    mission itself draws from ``numpy.random.default_rng(mission_seed)``.
    """
    return np.random.default_rng(np.random.SeedSequence(mission_seed).spawn(1)[0])

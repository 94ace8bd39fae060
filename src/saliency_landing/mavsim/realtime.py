"""The simulator served in real time: ``saliency-landing sim-vehicle``'s loop.

:func:`serve` steps a scenario's :class:`~saliency_landing.sim.simulation.Simulation` at
30 Hz of the monotonic clock behind a :class:`~.served.ServedVehicle`, listening on
``HOST:PORT`` (the UAV link, for ``saliency-landing uav``) and ``HOST:PORT+1`` (the station
link, for ``saliency-landing station``). The cameras are not served: the field commands read
their own ``--camera``. The wall clock is read here, at the edge, and nowhere in the logic.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from ..interfaces.mavlink import LinkConfig, open_link
from ..sim.scenario import Scenario
from ..sim.simulation import STATION_DT_S, Simulation
from .lockstep import bind
from .served import ServedIds, ServedVehicle


def serve(
    scenario: Scenario,
    *,
    seed: int,
    autopilot: str,
    host: str,
    port: int,
    key: bytes | None,
    duration_s: float | None = None,
    on_start: Callable[[ServedVehicle], Any] | None = None,
) -> dict[str, Any]:
    """Serve the scenario until touchdown, the scenario's end, ``duration_s`` of wall time or
    Ctrl-C; return the served side's counters with the mission time and touchdown."""
    sim = Simulation(scenario)
    sim.reset(seed)
    ids = ServedIds()
    t0 = time.monotonic()

    def clock() -> float:
        return time.monotonic() - t0

    def end(uri: str, sysid: int, compid: int, link_id: int):
        cfg = LinkConfig(
            uri=uri, system_id=sysid, component_id=compid, link_id=link_id, insecure=key is None
        )
        return open_link(cfg, key=key, clock=clock)

    uav = bind(end, f"{host}:{port}", ids.uav, 1)
    try:
        asv = bind(end, f"{host}:{port + 1}", ids.asv, 2)
    except Exception:
        uav.close()
        raise
    served = ServedVehicle(sim, autopilot, uav, asv, clock=clock, ids=ids)
    if on_start is not None:
        on_start(served)
    next_s = clock()
    try:
        while not sim.done and (duration_s is None or clock() < duration_s):
            served.serve()
            served.publish()
            served.relay("asv")
            served.relay("uav")
            sim.step(served.command(), STATION_DT_S)
            next_s += STATION_DT_S
            while (wait := next_s - clock()) > 0:
                uav.wait(min(wait, 0.005))
                served.serve()
    except KeyboardInterrupt:
        pass
    finally:
        uav.close()
        asv.close()
    out = served.counters()
    out["mission_time_s"] = round(sim.time_s, 2)
    td = sim.touchdown
    out["touchdown"] = None if td is None else {"surface": td.surface, "time_s": td.time_s}
    return out

"""The simulator as MAVLink vehicles: served autopilots, and a whole mission over local UDP.

* :mod:`.served`: :class:`ServedVehicle`, the simulated UAV's autopilot (PX4 or ArduPilot),
  the ASV's autopilot and the radio between them on a UAV link and a station link;
* :mod:`.lockstep`: :func:`run_mission_mavlink`, one mission in lock-step with every state,
  command and station message crossing UDP sockets on 127.0.0.1.

A composition above :mod:`saliency_landing.sim` and :mod:`saliency_landing.interfaces`, beside
:mod:`saliency_landing.runner`.
"""

from .lockstep import DEFAULT_PORT_BASE, LockstepClock, SimCamera, run_mission_mavlink
from .served import ServedIds, ServedVehicle

__all__ = [
    "DEFAULT_PORT_BASE",
    "LockstepClock",
    "ServedIds",
    "ServedVehicle",
    "SimCamera",
    "run_mission_mavlink",
]

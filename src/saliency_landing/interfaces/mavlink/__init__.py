"""The MAVLink 2 adapter: signed links, ENU <-> NED converters and the vehicle adapter.

* :mod:`.link`: :func:`open_link` opens a validated connection string as a signed
  :class:`MavlinkLink` with per-type and per-rejection counters;
* :mod:`.signing`: the 32-byte key file (:func:`write_key`, :func:`read_key`) and the
  signature check that counts unsigned, wrong-key and replayed packets;
* :mod:`.frames`: paired ENU <-> NED and FLU <-> FRD converters;
* :mod:`.vehicle`: :class:`MavlinkVehicle`, the ports served by a PX4 or ArduPilot vehicle;
* :mod:`.watchdog`: the typed reasons to stop commanding.
"""

from .autopilots import ARDUPILOT, PX4, AutopilotProfile, Flavour, Mode, profile_for
from .commands import CommandFailed, CommandResult, MavCmd, MavResult
from .frames import LocalNedFrame
from .link import Endpoint, LinkConfig, MavlinkLink, open_link, parse_uri
from .signing import SigningGuard, read_key, signing_timestamp, write_key
from .vehicle import MavlinkVehicle, VehicleNotReady
from .vehicle_io import VehicleConfig
from .watchdog import SafetyReason, SafetyStop, Watchdog, WatchdogLimits

__all__ = [
    "ARDUPILOT",
    "PX4",
    "AutopilotProfile",
    "CommandFailed",
    "CommandResult",
    "Endpoint",
    "Flavour",
    "LinkConfig",
    "LocalNedFrame",
    "MavCmd",
    "MavResult",
    "MavlinkLink",
    "MavlinkVehicle",
    "Mode",
    "SafetyReason",
    "SafetyStop",
    "SigningGuard",
    "VehicleConfig",
    "VehicleNotReady",
    "Watchdog",
    "WatchdogLimits",
    "open_link",
    "parse_uri",
    "profile_for",
    "read_key",
    "signing_timestamp",
    "write_key",
]

"""Test peers on local UDP: a fake UAV that records what the station sends, an ASV autopilot
and a companion that asks for assistance, each a signed MAVLink 2 link in a thread."""

from __future__ import annotations

import threading
import time

from saliency_landing.interfaces.mavlink import LinkConfig, open_link
from saliency_landing.interfaces.mavlink.station_link import PAYLOAD_ASSIST, encode_assist
from saliency_landing.interfaces.ports import AssistRequest

from .fake_autopilot import FakeAutopilot

KEPT = ("LANDING_TARGET", "TUNNEL", "GLOBAL_POSITION_INT")


class RecordingAutopilot(FakeAutopilot):
    """A fake autopilot that also keeps every LANDING_TARGET, TUNNEL and foreign
    GLOBAL_POSITION_INT it accepts (``seen``: type -> messages)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.seen: dict[str, list] = {k: [] for k in KEPT}

    def _handle(self, msg) -> None:
        if msg.get_type() in KEPT:
            self.seen[msg.get_type()].append(msg)
        super()._handle(msg)


class Peer:
    """A signed link to ``port`` sending ``messages(mav)`` every ``period_s`` in a thread."""

    def __init__(self, port: int, *, system_id: int, component_id: int, link_id: int, key, build):
        config = LinkConfig(
            uri=f"udpout:127.0.0.1:{port}",
            system_id=system_id,
            component_id=component_id,
            link_id=link_id,
            insecure=key is None,
        )
        self.link = open_link(config, key=key)
        self.build = build
        self.period_s = 0.05
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            for msg in self.build(self.link.mav):
                self.link.send(msg)
            self.link.receive()
            time.sleep(self.period_s)

    def __enter__(self) -> Peer:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.link.close()


def asv_messages(lat_deg: float, lon_deg: float, vel_ned_cms=(40, -30, 0), yaw_ned: float = 0.0):
    """The builder of an ASV autopilot's GLOBAL_POSITION_INT and level ATTITUDE."""

    def build(mav):
        lat, lon = round(lat_deg * 1e7), round(lon_deg * 1e7)
        return [
            mav.global_position_int_encode(1000, lat, lon, 2000, 0, *vel_ned_cms, 0),
            mav.attitude_encode(1000, 0.0, 0.0, yaw_ned, 0.0, 0.0, 0.0),
        ]

    return build


def assist_messages(station_system_id: int = 2, station_component_id: int = 191):
    """The builder of a companion's assistance requests (TUNNEL) to the station."""

    def build(mav):
        length, payload = encode_assist(AssistRequest(sent_time_s=0.0), 1.0)
        return [
            mav.tunnel_encode(
                station_system_id, station_component_id, PAYLOAD_ASSIST, length, payload
            )
        ]

    return build

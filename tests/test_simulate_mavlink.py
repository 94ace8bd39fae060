"""``simulate --mavlink``: a mission over MAVLink 2 on local UDP flies as the in-process one."""

from __future__ import annotations

import socket
import threading

import pytest

from interfaces.spoofer import free_port_pair, spoof_packets
from saliency_landing.interfaces.ports import Outcome
from saliency_landing.mavsim import run_mission_mavlink
from saliency_landing.runner import run_mission
from saliency_landing.sim.scenario import load_scenario

KEY = bytes(range(32))
SEED = 1
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def quick():
    return load_scenario("quick")


@pytest.fixture(scope="module")
def in_process(quick):
    return run_mission(quick, seed=SEED, snapshots=False).summary


class Spoofer:
    """Unsigned and wrong-key LANDING_TARGET and position setpoints to both ports, 20 Hz."""

    def __init__(self, port_base: int):
        self.ports = (port_base, port_base + 1)
        self.sent = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            while not self._stop.wait(0.05):
                for packet in spoof_packets(None) + spoof_packets(bytes(32)):
                    for port in self.ports:
                        sock.sendto(packet, ("127.0.0.1", port))
                        self.sent += 1

    def __enter__(self) -> Spoofer:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)


def _same_landing(summary, reference) -> None:
    assert summary["outcome"] == reference["outcome"] == Outcome.LANDED
    assert summary["landed_on"] == reference["landed_on"]
    assert abs(summary["landing_error_m"] - reference["landing_error_m"]) <= 0.02


def test_px4_mission_under_spoofing_lands_as_in_process(quick, in_process):
    port = free_port_pair()
    with Spoofer(port) as spoofer:
        result = run_mission_mavlink(quick, seed=SEED, autopilot="px4", port_base=port, key=KEY)
    s = result.summary
    _same_landing(s, in_process)
    rejected = s["mavlink"]["rejected"]
    assert spoofer.sent > 0
    assert rejected["unsigned"] > 0 and rejected["wrong_key"] > 0
    # the served autopilot never took a spoofed setpoint or landing target
    served = s["mavlink"]["served"]
    assert served["setpoints"] == s["mavlink"]["companion"]["setpoints_sent"]
    lt = served["landing_target"]
    assert lt["frames"] == [1] and lt["rate_hz"] >= 10 and lt["error_m"]["p95"] <= 0.05


def test_ardupilot_mission_lands_as_in_process(quick, in_process):
    result = run_mission_mavlink(
        quick, seed=SEED, autopilot="ardupilot", port_base=free_port_pair(), key=KEY
    )
    s = result.summary
    _same_landing(s, in_process)
    assert s["mavlink"]["served"]["commands"]["NAV_TAKEOFF"] == 1
    lt = s["mavlink"]["landing_target"]
    assert lt["frames"] == [12] and lt["rate_hz"] >= 10 and lt["error_m"]["p95"] <= 0.05
    assert s["mavlink"]["rejected"] == {"unsigned": 0, "wrong_key": 0, "replayed": 0}


def test_heartbeat_lost_mid_search_stops_the_setpoints(quick):
    stop_s = 66.0  # the quick mission searches from about 65.5 s
    result = run_mission_mavlink(
        quick,
        seed=SEED,
        autopilot="px4",
        port_base=free_port_pair(),
        key=KEY,
        heartbeat_stop_s=stop_s,
    )
    s = result.summary
    assert s["outcome"] == Outcome.ABORTED
    assert s["abort_reason"].startswith("safety stop: heartbeat lost")
    mav = s["mavlink"]
    assert mav["companion"]["safety_stop"]["reason"] == "heartbeat lost"
    assert stop_s < mav["safety_stop_time_s"] <= stop_s + 2.0 + 0.1
    assert mav["setpoints_after_stop"] == 0
    assert s["final_phase"] in ("local_search", "global_search", "close_in")

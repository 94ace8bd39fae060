"""The ASV's plan and the current forecast over MAVLink: chunks, reassembly, drops, the link."""

from __future__ import annotations

import math
import struct
import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mav2

from saliency_landing.camera import upward_camera
from saliency_landing.deck import Deck
from saliency_landing.interfaces.mavlink import LinkConfig, open_link
from saliency_landing.interfaces.mavlink.station_link import (
    PAYLOAD_ASV_PLAN,
    PAYLOAD_CURRENT,
    PLAN_WAYPOINTS_PER_CHUNK,
    PlanAssembler,
    StationDecoder,
    StationIds,
    StationLink,
    decode_current,
    encode_current,
    encode_plan,
)
from saliency_landing.interfaces.ports import AsvPlan, CurrentForecast, PositionReport
from saliency_landing.mission.station import HelipadStation

from .conftest import KEY
from .peers import Peer, RecordingAutopilot, asv_messages

SENT_BOOT_S, START_BOOT_S, ORIGIN_S = 250.125, 290.5, 200.0


def _route(n: int) -> tuple[tuple[float, float], ...]:
    """``n`` waypoints near Lisbon, 7-decimal degrees (exact in degE7)."""
    return tuple((38.6606 + 1.23e-5 * i, -9.2034 - 4.56e-5 * i) for i in range(n))


def _chunks(plan: AsvPlan, sequence: int = 7) -> list[list[int]]:
    pairs = encode_plan(plan, sequence=sequence, uav_boot_s=SENT_BOOT_S, start_boot_s=START_BOOT_S)
    return [payload for _, payload in pairs]


def _assemble(assembler: PlanAssembler, payloads) -> list[AsvPlan]:
    got = (assembler.add(p, time_origin_s=ORIGIN_S) for p in payloads)
    return [plan for plan in got if plan is not None]


@pytest.mark.parametrize(("n", "loop", "chunks"), [(1, False, 1), (13, True, 2), (40, False, 4)])
def test_a_route_round_trips_in_its_chunks(n, loop, chunks):
    plan = AsvPlan(
        sent_time_s=0.0, waypoints_latlon_deg=_route(n), speed_mps=0.6, start_time_s=0.0, loop=loop
    )
    pairs = encode_plan(plan, sequence=7, uav_boot_s=SENT_BOOT_S, start_boot_s=START_BOOT_S)
    assert len(pairs) == chunks == math.ceil(n / PLAN_WAYPOINTS_PER_CHUNK)
    last = n - PLAN_WAYPOINTS_PER_CHUNK * (chunks - 1)
    assert [length for length, _ in pairs] == [32 + 8 * 12] * (chunks - 1) + [32 + 8 * last]
    assert all(len(payload) == 128 for _, payload in pairs)
    (back,) = _assemble(PlanAssembler(), [p for _, p in pairs])
    assert back.sent_time_s == pytest.approx(SENT_BOOT_S - ORIGIN_S, abs=1e-6)
    assert back.start_time_s == pytest.approx(START_BOOT_S - ORIGIN_S, abs=1e-6)
    assert (back.adrift, back.loop, back.speed_mps) == (False, loop, 0.6)
    assert len(back.waypoints_latlon_deg) == n
    np.testing.assert_allclose(back.waypoints_latlon_deg, plan.waypoints_latlon_deg, atol=1e-7)


def test_an_adrift_plan_is_one_chunk_without_waypoints():
    plan = AsvPlan(sent_time_s=3.0, adrift=True, start_time_s=40.0)
    ((length, payload),) = encode_plan(plan, sequence=0, uav_boot_s=10.0, start_boot_s=47.0)
    assert length == 32
    (back,) = _assemble(PlanAssembler(), [payload])
    assert back == AsvPlan(
        sent_time_s=10.0 - ORIGIN_S, adrift=True, start_time_s=47.0 - ORIGIN_S, speed_mps=0.0
    )


@pytest.mark.parametrize("sigma", [0.05, None])
def test_a_forecast_round_trips_with_or_without_its_sigma(sigma):
    forecast = CurrentForecast(0.0, (0.17, -0.23), sigma)
    length, payload = encode_current(forecast, 123.456789)
    assert (length, len(payload)) == (32, 128)
    back = decode_current(payload, time_origin_s=100.0)
    assert back.sent_time_s == pytest.approx(23.456789, abs=1e-6)
    assert back.current_enu_mps == (0.17, -0.23)
    assert back.sigma_mps == sigma


def test_a_copy_missing_a_chunk_is_dropped_and_the_next_copy_arrives():
    plan = AsvPlan(sent_time_s=0.0, waypoints_latlon_deg=_route(40), speed_mps=1.0)
    first, second = _chunks(plan, sequence=1), _chunks(plan, sequence=2)
    assembler = PlanAssembler()
    assert _assemble(assembler, first[:2] + first[3:]) == []
    (back,) = _assemble(assembler, second)
    assert len(back.waypoints_latlon_deg) == 40
    assert assembler.counts["incomplete"] == 1 and assembler.counts["complete"] == 1


def test_duplicated_chunks_and_copies_yield_the_plan_once():
    plan = AsvPlan(sent_time_s=0.0, waypoints_latlon_deg=_route(13), speed_mps=1.0)
    chunks = _chunks(plan)
    assembler = PlanAssembler()
    plans = _assemble(assembler, [chunks[0], chunks[0], chunks[1], chunks[1], *chunks])
    assert len(plans) == 1
    np.testing.assert_allclose(plans[0].waypoints_latlon_deg, _route(13), atol=1e-7)
    assert assembler.counts["duplicate"] == 4  # chunk 0 once, then chunk 1 and both again
    # chunks out of order complete the copy too
    (back,) = _assemble(PlanAssembler(), chunks[::-1])
    assert back == plans[0]


def _patched(payload: list[int], fmt: str, offset: int, value) -> list[int]:
    data = bytearray(payload)
    struct.pack_into(fmt, data, offset, value)
    return list(data)


def test_garbage_plan_payloads_are_dropped_and_counted():
    plan = AsvPlan(sent_time_s=0.0, waypoints_latlon_deg=_route(13), speed_mps=1.0)
    good = _chunks(plan)
    rng = np.random.default_rng(5)
    garbage = [
        list(rng.integers(0, 256, 128)),  # noise
        list(bytes(20)),  # too short
        _patched(good[0], "<B", 19, 3),  # chunk count 3 for 13 waypoints
        _patched(good[1], "<B", 18, 2),  # chunk index 2 of 2
        _patched(good[0], "<B", 20, 4),  # an undefined flag
        _patched(good[0], "<d", 21, math.nan),  # speed NaN
        _patched(good[0], "<d", 21, -1.0),  # speed < 0
        _patched(good[1], "<B", 31, 2),  # 2 waypoints in the last chunk of 13
        _patched(good[0], "<i", 32, 900_000_001),  # latitude beyond 90 deg
        _patched(good[0], "<i", 36, -1_800_000_001),  # longitude beyond -180 deg
        _patched(good[0], "<H", 29, 0),  # a waypoint count its chunks do not hold
    ]
    assembler = PlanAssembler()
    assert _assemble(assembler, garbage) == []
    assert assembler.counts["bad"] == len(garbage) and assembler.counts["complete"] == 0
    assert len(_assemble(assembler, good)) == 1


def test_a_chunk_that_contradicts_its_copy_drops_the_copy():
    plan = AsvPlan(sent_time_s=0.0, waypoints_latlon_deg=_route(13), speed_mps=1.0)
    chunks = _chunks(plan)
    assembler = PlanAssembler()
    assert _assemble(assembler, [chunks[0], _patched(chunks[0], "<i", 32, 0), chunks[1]]) == []
    assert assembler.counts["bad"] == 1


def test_encode_plan_refuses_waypoints_off_the_globe_and_too_long_routes():
    plan = AsvPlan(sent_time_s=0.0, waypoints_latlon_deg=((91.0, 0.0),), speed_mps=1.0)
    with pytest.raises(
        ValueError, match=r"^lat_deg = 91.0: must be a finite number in \[-90, 90\]"
    ):
        encode_plan(plan, sequence=0, uav_boot_s=0.0, start_boot_s=0.0)
    plan = AsvPlan(sent_time_s=0.0, waypoints_latlon_deg=((0.0, 0.0),) * 3061, speed_mps=1.0)
    with pytest.raises(ValueError, match=r"^waypoints_latlon_deg: 3061 waypoints: at most 3060$"):
        encode_plan(plan, sequence=0, uav_boot_s=0.0, start_boot_s=0.0)


# ----------------------------------------------------------------- as MAVLink messages


def _wire(messages, *, src=(2, 191)) -> list:
    """``messages`` packed by ``src`` and parsed back, as a receiver gets them."""
    sender = mav2.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    wire = mav2.MAVLink(None)
    return [wire.decode(bytearray(m.pack(sender))) for m in messages]


def _tunnel(payload_type: int, payload: list[int], *, to=(1, 191)):
    return mav2.MAVLink_tunnel_message(to[0], to[1], payload_type, 128, payload)


def test_the_decoder_keeps_the_order_and_drops_bad_forecasts():
    plan = AsvPlan(sent_time_s=0.0, waypoints_latlon_deg=_route(13), speed_mps=1.0, loop=True)
    first, second = _chunks(plan)
    good = encode_current(CurrentForecast(0.0, (0.1, 0.2)), SENT_BOOT_S)[1]
    bad = [
        encode_current(CurrentForecast(0.0, (math.nan, 0.2)), SENT_BOOT_S)[1],
        encode_current(CurrentForecast(0.0, (0.1, 0.2), -0.1), SENT_BOOT_S)[1],
        encode_current(CurrentForecast(0.0, (0.1, 0.2), math.inf), SENT_BOOT_S)[1],
    ]
    position = mav2.MAVLink_global_position_int_message(250_000, 386_606_000, 0, 0, 0, 0, 0, 0, 0)
    messages = [
        _tunnel(PAYLOAD_ASV_PLAN, first),
        position,
        *(_tunnel(PAYLOAD_CURRENT, b) for b in bad),
        _tunnel(PAYLOAD_ASV_PLAN, second, to=(1, 190)),  # another component's: not ours
        _tunnel(PAYLOAD_ASV_PLAN, second),
        _tunnel(PAYLOAD_CURRENT, good),
    ]
    decoder = StationDecoder(station_system_id=2, station_component_id=191, us=(1, 191))
    out = decoder.decode(_wire(messages[:3]), time_origin_s=ORIGIN_S)
    out += decoder.decode(_wire(messages[3:]), time_origin_s=ORIGIN_S)
    assert [type(m) for m in out] == [PositionReport, AsvPlan, CurrentForecast]
    assert out[1].loop and len(out[1].waypoints_latlon_deg) == 13
    assert out[2] == CurrentForecast(SENT_BOOT_S - ORIGIN_S, (0.1, 0.2), None)
    assert decoder.counts == {"plan_complete": 1, "current_bad": 3, "motion_bad": 0}
    # another sender's copy is not the station's
    spoofed = _wire([_tunnel(PAYLOAD_ASV_PLAN, p) for p in _chunks(plan)], src=(3, 191))
    assert decoder.decode(spoofed, time_origin_s=ORIGIN_S) == []


def test_the_deck_station_sends_its_plan_and_forecast_to_the_companion():
    route = _route(30)
    with RecordingAutopilot("px4", key=KEY) as fake:
        link = open_link(
            LinkConfig(uri=fake.uri, system_id=2, component_id=191, link_id=4), key=KEY
        )
        sl = StationLink(link, StationIds(uav_system_id=1))
        sl.poll()  # the first HEARTBEAT binds the station's UDP port
        start_s = sl.clock() + 12.5  # 12.5 s from now on the station's clock
        plan = AsvPlan(
            sent_time_s=0.0, waypoints_latlon_deg=route, speed_mps=0.8, start_time_s=start_s
        )
        forecast = CurrentForecast(0.0, (0.2, -0.1), None)
        station = HelipadStation(upward_camera(), marker_size_m=0.3, plan=plan, forecast=forecast)
        deck = Deck(sl, station, None)
        asv = Peer(
            link.local_address[1],
            system_id=2,
            component_id=1,
            link_id=5,
            key=KEY,
            build=asv_messages(38.6607, -9.2033),
        )
        with asv:
            end = time.monotonic() + 6.0
            while time.monotonic() < end and len(fake.seen["TUNNEL"]) < 4:
                deck.step()
        boot_minus_local_s = fake.boot_ms() / 1000 - sl.clock()
        link.close()
        decoder = StationDecoder(station_system_id=2, station_component_id=191, us=(1, 191))
        got = decoder.decode(fake.seen["TUNNEL"], time_origin_s=0.0)
    assert sl.counters()["station_sent"]["plan_chunks"] == 3
    back_plan, back_forecast = got
    np.testing.assert_allclose(back_plan.waypoints_latlon_deg, route, atol=1e-7)
    # the start on the UAV's boot clock: the station's start time plus the clocks' offset
    assert back_plan.start_time_s == pytest.approx(start_s + boot_minus_local_s, abs=0.05)
    assert back_plan.start_time_s - back_plan.sent_time_s == pytest.approx(12.5, abs=0.5)
    assert back_forecast.current_enu_mps == (0.2, -0.1) and back_forecast.sigma_mps is None
    assert back_plan.sent_time_s == pytest.approx(fake.boot_ms() / 1000, abs=0.5)


# ----------------------------------------------------------------- the lock-step simulation


def _plans_received(monkeypatch, fly) -> list[AsvPlan]:
    """The plans (and forecasts) the controller's inbox received while ``fly()`` ran."""
    from saliency_landing.mission.controller import MissionController

    got: list = []
    step = MissionController.step

    def recording(self, time_s, state, frame, messages=()):
        got.extend(m for m in messages if isinstance(m, AsvPlan | CurrentForecast))
        return step(self, time_s, state, frame, messages)

    monkeypatch.setattr(MissionController, "step", recording)
    fly()
    monkeypatch.undo()
    return got


@pytest.mark.slow
@pytest.mark.parametrize("name", ["survey-asv", "drifting-asv"])
def test_lockstep_delivers_the_in_process_plan_and_forecast(monkeypatch, name):
    import dataclasses

    from saliency_landing.mavsim import run_mission_mavlink
    from saliency_landing.runner import run_mission
    from saliency_landing.sim.scenario import load_scenario

    from .spoofer import free_port_pair

    scenario = dataclasses.replace(load_scenario(name), duration_s=1.5)
    inproc = _plans_received(monkeypatch, lambda: run_mission(scenario, seed=1, snapshots=False))
    over = _plans_received(
        monkeypatch,
        lambda: run_mission_mavlink(scenario, seed=1, port_base=free_port_pair(), snapshots=False),
    )
    kinds = [type(m) for m in inproc]
    assert kinds == [type(m) for m in over] and AsvPlan in kinds
    assert (CurrentForecast in kinds) == (name == "drifting-asv")
    for a, b in zip(inproc, over, strict=True):
        assert b.sent_time_s == pytest.approx(a.sent_time_s, abs=0.05)
        if isinstance(a, CurrentForecast):
            assert b == dataclasses.replace(a, sent_time_s=b.sent_time_s)
            continue
        assert (b.adrift, b.loop, b.speed_mps) == (a.adrift, a.loop, a.speed_mps)
        assert b.start_time_s == pytest.approx(a.start_time_s, abs=1e-3)
        assert len(b.waypoints_latlon_deg) == len(a.waypoints_latlon_deg)
        if a.waypoints_latlon_deg:
            np.testing.assert_allclose(b.waypoints_latlon_deg, a.waypoints_latlon_deg, atol=1e-7)

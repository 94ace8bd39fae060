"""The deck station over MAVLink: encodings, LANDING_TARGET per autopilot, spoofs rejected."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from saliency_landing.camera import upward_camera
from saliency_landing.deck import Deck
from saliency_landing.interfaces.mavlink import LinkConfig, open_link
from saliency_landing.interfaces.mavlink.station_link import (
    PAYLOAD_DECK_MOTION,
    PAYLOAD_RELATIVE_POSE,
    StationDecoder,
    StationIds,
    StationLink,
    decode_assist,
    decode_motion,
    decode_pose,
    encode_assist,
    encode_motion,
    encode_pose,
)
from saliency_landing.interfaces.ports import (
    AssistRequest,
    DeckMotionReport,
    Frame,
    RelativePoseReport,
)
from saliency_landing.mission.station import HelipadStation
from saliency_landing.perception.marker import MarkerPose

from .conftest import KEY
from .fake_autopilot import HOME_NED_M
from .peers import Peer, RecordingAutopilot, assist_messages, asv_messages
from .spoofer import send_to
from .test_mavlink_link import OTHER_KEY, T0

ASV_LAT, ASV_LON = 38.6607, -9.2033
#: the marker 0.5 m to port of the deck camera (OpenCV axes: x port, y stern, z zenith), 4 m up
MARKER_CAM_M = np.array([0.5, 0.0, 4.0])


def test_pose_payload_round_trips_in_float32():
    report = RelativePoseReport(
        sent_time_s=0.0,
        relative_enu_m=np.array([1.25, -0.5, 6.0]),
        marker_id=3,
        reprojection_error_px=0.75,
        asv_velocity_enu_mps=np.array([0.4, -0.3]),
    )
    length, payload = encode_pose(report, uav_boot_s=123.456789)
    assert (length, len(payload)) == (38, 128)
    back = decode_pose(payload, time_origin_s=100.0)
    assert back.sent_time_s == pytest.approx(23.456789, abs=1e-6)
    np.testing.assert_allclose(back.relative_enu_m, report.relative_enu_m, rtol=1e-7)
    np.testing.assert_allclose(back.asv_velocity_enu_mps, [0.4, -0.3, 0.0], rtol=1e-7)
    assert (back.marker_id, back.reprojection_error_px) == (3, 0.75)
    _, payload = encode_assist(AssistRequest(sent_time_s=0.0, active=False), 5.0)
    assert decode_assist(payload) == AssistRequest(sent_time_s=5.0, active=False)


class _PlantedEstimator:
    """Sees the marker at MARKER_CAM_M in every frame."""

    def estimate(self, image):
        return MarkerPose(MARKER_CAM_M, np.eye(3), np.zeros(3), 0, 0.4, np.zeros((4, 2)))


class _EveryTick:
    """A new frame at each call, captured now (local clock)."""

    def __init__(self):
        self.frame = Frame(0.0, np.zeros((8, 8, 3), np.uint8), upward_camera())

    def latest(self):
        return time.monotonic(), self.frame


def _station_run(fake, *, want: int = 5, timeout_s: float = 6.0) -> StationLink:
    """Run a deck station against ``fake`` (the UAV) with an ASV and a companion peer."""
    link = open_link(LinkConfig(uri=fake.uri, system_id=2, component_id=191, link_id=4), key=KEY)
    station = HelipadStation(upward_camera(), marker_size_m=0.3, estimator=_PlantedEstimator())
    sl = StationLink(link, StationIds(uav_system_id=1))
    sl.poll()  # the first HEARTBEAT binds the station's UDP port
    port = link.local_address[1]
    deck = Deck(sl, station, _EveryTick())
    asv = Peer(
        port, system_id=2, component_id=1, link_id=5, key=KEY, build=asv_messages(ASV_LAT, ASV_LON)
    )
    companion = Peer(
        port, system_id=1, component_id=191, link_id=6, key=KEY, build=assist_messages()
    )
    with asv, companion:
        end = time.monotonic() + timeout_s
        # until `want` relative poses and a landing target have reached the UAV's autopilot
        while time.monotonic() < end and (
            sum(m.payload_type == PAYLOAD_RELATIVE_POSE for m in fake.seen["TUNNEL"]) < want
            or not fake.seen["LANDING_TARGET"]
        ):
            deck.step()
    link.close()
    return sl


@pytest.mark.parametrize(
    ("flavour", "frame", "expected"),
    [
        # UAV-to-target, true NED: 0.5 m east (the marker is west of the camera), 4 m down
        ("px4", 1, HOME_NED_M + np.array([0.0, 0.5, 4.0])),
        # the fake UAV heads 0.3 rad east of north, level: Rz(0.3)^T [0, 0.5, 4]
        ("ardupilot", 12, np.array([0.5 * math.sin(0.3), 0.5 * math.cos(0.3), 4.0])),
    ],
)
def test_station_sends_landing_target_in_the_autopilots_frame(flavour, frame, expected):
    with RecordingAutopilot(flavour, key=KEY) as fake:
        sl = _station_run(fake)
        targets = fake.seen["LANDING_TARGET"]
        assert len(targets) >= 5
        for t in targets:
            assert (t.get_srcSystem(), t.get_srcComponent()) == (2, 191)
            assert (t.frame, t.position_valid, t.target_num) == (frame, 1, 0)
            np.testing.assert_allclose([t.x, t.y, t.z], expected, atol=1e-5)
            assert t.distance == pytest.approx(math.sqrt(0.25 + 16.0), rel=1e-6)
        # timestamps: the station's clock at capture, increasing
        stamps = [t.time_usec for t in targets]
        assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
        # the companion's copy: the same relative pose, in grid ENU, on the UAV's clock
        decoder = StationDecoder(station_system_id=2, station_component_id=191, us=(1, 191))
        reports = decoder.decode(fake.seen["TUNNEL"], time_origin_s=0.0)
        poses = [p for p in reports if isinstance(p, RelativePoseReport)]
        # the rest: the deck's motion in the tick the request came (no frame taken in it yet)
        assert poses and all(isinstance(p, DeckMotionReport) for p in reports if p not in poses)
        c = sl.convergence_rad
        west_grid = np.array([-0.5 * math.cos(c), -0.5 * math.sin(c), 4.0])
        np.testing.assert_allclose(poses[-1].relative_enu_m, west_grid, atol=1e-6)
        assert poses[-1].sent_time_s == pytest.approx(fake.boot_ms() / 1000, abs=0.5)
        vel = poses[-1].asv_velocity_enu_mps  # 0.4 m/s north, 0.3 m/s west (NED cm/s)
        np.testing.assert_allclose(
            vel[:2],
            [-0.3 * math.cos(c) - 0.4 * math.sin(c), 0.4 * math.cos(c) - 0.3 * math.sin(c)],
            atol=1e-6,
        )
        assert sl.counters()["station_sent"]["position"] >= 1
        positions = [m for m in fake.seen["GLOBAL_POSITION_INT"] if m.get_srcComponent() == 191]
        assert positions[0].lat == round(ASV_LAT * 1e7) and positions[0].vx == 40


class _Sink:
    def write(self, data: bytes) -> None:
        pass


def _landing_target_packet(key: bytes | None, timestamp: int) -> bytes:
    from pymavlink.dialects.v20 import ardupilotmega as v20

    mav = v20.MAVLink(_Sink(), srcSystem=2, srcComponent=191)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = 4
        mav.signing.timestamp = timestamp
    msg = mav.landing_target_encode(1, 0, 1, 0, 0, 1.0, 0, 0, 50.0, 50.0, 0.0, [1, 0, 0, 0], 2, 1)
    return bytes(msg.pack(mav))


def test_spoofed_landing_targets_are_rejected_and_counted():
    with RecordingAutopilot("px4", key=KEY) as fake:
        address = ("127.0.0.1", fake.port)
        send_to(address, _landing_target_packet(None, 0))
        send_to(address, _landing_target_packet(OTHER_KEY, T0 + 10**9))
        _station_run(fake, want=2)
        counters = fake.link.counters()
        assert counters["rejected_unsigned"] == 1 and counters["rejected_wrong_key"] == 1
        # only the station's signed targets arrived: none at the spoofed 50 m
        assert fake.seen["LANDING_TARGET"]
        assert all(abs(t.x) < 10 for t in fake.seen["LANDING_TARGET"])


def test_a_forwarded_global_position_becomes_a_report_with_its_velocity():
    from pymavlink.dialects.v20 import common as mav2

    msg = mav2.MAVLink_global_position_int_message(
        time_boot_ms=12_500,
        lat=386_606_000,
        lon=-92_034_000,
        alt=0,
        relative_alt=0,
        vx=40,
        vy=-30,
        vz=0,
        hdg=0,
    )
    sender = mav2.MAVLink(None, srcSystem=2, srcComponent=191)
    sender.robust_parsing = True
    wire = mav2.MAVLink(None)
    (decoded,) = [wire.decode(bytearray(msg.pack(sender)))]
    decoder = StationDecoder(station_system_id=2, station_component_id=191, us=(1, 191))
    (report,) = decoder.decode([decoded], time_origin_s=2.5)
    assert report.sent_time_s == pytest.approx(10.0)
    assert (report.lat_deg, report.lon_deg) == pytest.approx((38.6606, -9.2034))
    # 0.4 m/s north (vx) and 0.3 m/s west (vy = -30 cm/s east): (east, north) = (-0.3, 0.4).
    assert report.velocity_enu_mps == pytest.approx((-0.3, 0.4))


def test_deck_motion_payload_round_trips_and_the_decoder_reads_it():
    from pymavlink.dialects.v20 import common as mav2

    report = DeckMotionReport(0.0, np.array([0.75, -1.25, 0.1]))
    length, payload = encode_motion(report, uav_boot_s=42.5)
    assert (length, len(payload)) == (20, 128)
    back = decode_motion(payload, time_origin_s=2.5)
    assert back.sent_time_s == pytest.approx(40.0)
    np.testing.assert_allclose(back.asv_velocity_enu_mps, [0.75, -1.25, 0.1], rtol=1e-7)
    sender = mav2.MAVLink(None, srcSystem=2, srcComponent=191)
    wire = mav2.MAVLink(None)
    bad = encode_motion(DeckMotionReport(0.0, np.array([math.nan, 0.0, 0.0])), 43.0)
    tunnels = [
        mav2.MAVLink_tunnel_message(1, 191, PAYLOAD_DECK_MOTION, n, p)
        for n, p in ((length, payload), bad)
    ]
    decoded = [wire.decode(bytearray(m.pack(sender))) for m in tunnels]
    decoder = StationDecoder(station_system_id=2, station_component_id=191, us=(1, 191))
    (got,) = decoder.decode(decoded, time_origin_s=2.5)
    assert isinstance(got, DeckMotionReport) and got.sent_time_s == pytest.approx(40.0)
    assert decoder.counts["motion_bad"] == 1

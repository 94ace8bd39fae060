"""``saliency-landing track``: rendered clips with known truth, run through the command line."""

import json
import math

import av
import numpy as np
import pytest

from saliency_landing.cli import main
from saliency_landing.config import Params
from saliency_landing.geo import LocalFrame
from saliency_landing.interfaces.video import Mp4Writer, VideoFileSource
from saliency_landing.perception.saliency import CHANNELS
from saliency_landing.sim.render import DownCameraRenderer, UpCameraRenderer
from saliency_landing.sim.scenario import scenario_from_dict
from saliency_landing.sim.world import World
from saliency_landing.track import TrackOptions, default_camera, load_appearance, run_track
from test_flightlog import ATTITUDE, HOME, px4_flight, write_ulog

FPS = 10.0
YAW = 0.3  # ENU yaw of the clips, rad


@pytest.fixture(scope="module")
def world():
    sc = scenario_from_dict(
        {"name": "track", "home": {"lat": HOME[0], "lon": HOME[1]}, "surface": {"sea_state": 0}}
    )
    return World(sc, np.random.default_rng(3))


def render_clip(world, path, poses, yaw=lambda t: YAW):
    """Write the down-camera frames at ``poses`` [(t, x, y, height above the deck)] to an mp4;
    return each frame's truth."""
    down = DownCameraRenderer(world)
    rng = np.random.default_rng(5)
    deck = float(world.helipad_pose(0.0)[0][2])
    truths = []
    with Mp4Writer(path, 640, 480, fps=FPS) as writer:
        for t, x, y, h in poses:
            image, truth = down.render(t, [x, y, deck + h], yaw(t), [0.0, 0.0, 0.0], rng)
            writer.write(image, t)
            truths.append(truth)
    return truths


def hover(k):
    t = k / FPS
    return t, 1.5 * math.sin(0.5 * k), 1.0 * math.cos(0.4 * k), 9.0


def descent(k):
    t = k / FPS
    return t, 0.8 * math.sin(0.3 * k) - 0.5, 0.6 * math.cos(0.2 * k), 12.0 - 0.25 * k


@pytest.fixture(scope="module")
def hover_clip(world, tmp_path_factory):
    path = tmp_path_factory.mktemp("clips") / "hover.mp4"
    return path, render_clip(world, path, [hover(k) for k in range(24)])


def read_lines(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def hits(frames, truths):
    """(frames where the helipad is found within half its radius, frames fully in view)."""
    found = full = 0
    for line, truth in zip(frames, truths, strict=True):
        if not truth.helipad_fully_in_view:
            continue
        full += 1
        det = line["helipad"]
        if det is not None:
            (x, y), (tx, ty) = det["center_px"], truth.helipad_center_px
            found += math.hypot(x - tx, y - ty) <= 0.5 * truth.helipad_radius_px
    return found, full


def decoded_frames(path):
    with av.open(str(path)) as container:
        return sum(1 for _ in container.decode(video=0))


def test_track_finds_the_helipad_where_it_is(hover_clip, tmp_path):
    clip, truths = hover_clip
    out = tmp_path / "out"
    assert main(["track", str(clip), "--out", str(out), "--altitude", "9", "--quiet"]) == 0
    frames = read_lines(out / "frames.jsonl")
    assert len(frames) == decoded_frames(clip) == decoded_frames(out / "track.mp4") == 24
    assert [f["time_s"] for f in frames] == pytest.approx([k / FPS for k in range(24)], abs=1e-3)
    found, full = hits(frames, truths)
    assert full >= 16 and found >= 0.95 * full
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["frames"] == 24
    assert summary["helipad_frames"] == sum(f["helipad"] is not None for f in frames)
    assert all(o["ground_enu_m"] is None for f in frames for o in f["objects"])  # no log


def test_a_template_image_of_the_pad(hover_clip, tmp_path):
    import cv2

    from saliency_landing.perception.helipad import helipad_pattern

    pad = tmp_path / "pad.png"
    cv2.imwrite(str(pad), helipad_pattern(400))
    clip, truths = hover_clip
    argv = ["track", str(clip), "--out", str(tmp_path), "--altitude", "9", "--quiet"]
    assert main([*argv, "--template", str(pad)]) == 0
    found, full = hits(read_lines(tmp_path / "frames.jsonl"), truths)
    assert full >= 16 and found >= 0.95 * full
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.zeros((100, 100), np.uint8))
    assert main([*argv, "--template", str(blank)]) == 2


def test_a_logs_altitude_and_pose_give_ground_positions(world, tmp_path):
    clip = tmp_path / "descent.mp4"
    poses = {k: descent(k) for k in range(24)}
    yaw = lambda t: YAW + 0.2 * t  # noqa: E731
    truths = render_clip(world, clip, poses.values(), yaw)
    offset = 100.0  # log time = video time + 100 s
    conv = LocalFrame(*HOME).convergence_rad

    def pose(t):
        return descent((t - offset) * FPS)

    topics = px4_flight(
        np.arange(offset - 0.5, offset + 3.0, 0.05),
        north=lambda t: pose(t)[2],
        east=lambda t: pose(t)[1],
        altitude=lambda t: pose(t)[3],
        yaw_ned=lambda t: math.pi / 2 + conv - yaw(t - offset),
    )
    log = write_ulog(tmp_path / "flight.ulg", topics)
    out = tmp_path / "out"
    argv = ["track", str(clip), "--out", str(out), "--log", str(log), "--log-offset", "100"]
    assert main([*argv, "--quiet"]) == 0
    frames = read_lines(out / "frames.jsonl")
    assert [f["altitude_m"] for f in frames] == pytest.approx(
        [12.0 - 0.25 * k for k in range(24)], abs=2e-3
    )
    found, full = hits(frames, truths)
    assert full >= 16 and found >= 0.95 * full
    # the helipad's centre is the ENU origin: its ground position from the logged pose
    grounds = [f["helipad"]["ground_enu_m"] for f in frames if f["helipad"] is not None]
    assert len(grounds) >= 16
    assert np.max(np.hypot(*np.array(grounds).T)) < 0.15
    assert frames[0]["vehicle"]["yaw_rad"] == pytest.approx(YAW, abs=1e-4)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["altitude"] == {"source": "log", "log": str(log), "offset_s": 100.0}


def test_learn_then_use_the_appearance(world, hover_clip, tmp_path):
    clip = tmp_path / "takeoff.mp4"
    render_clip(world, clip, [(k / FPS, 0.2, -0.1, 2.0 + 0.6 * k) for k in range(20)])
    out = tmp_path / "learn"
    # the learning indexes the appearance by each frame's altitude: the takeoff's log
    times = np.arange(0.0, 2.5, 0.05)
    topics = px4_flight(
        times,
        north=lambda t: -0.1,
        east=lambda t: 0.2,
        altitude=lambda t: 2.0 + 6.0 * t,
        yaw_ned=lambda t: math.pi / 2 + LocalFrame(*HOME).convergence_rad - YAW,
    )
    log = write_ulog(tmp_path / "takeoff.ulg", topics)
    argv = ["track", str(clip), "--out", str(out), "--log", str(log), "--learn", "--quiet"]
    assert main(argv) == 0
    frames = read_lines(out / "frames.jsonl")
    learned = [f["altitude_m"] for f in frames if f["learned_box_px"] is not None]
    assert len(learned) >= 10
    memory = load_appearance(out / "appearance.npz", CHANNELS)
    assert [e.altitude_m for e in memory.entries] == pytest.approx(learned, abs=2e-3)
    used = tmp_path / "used"
    argv = ["track", str(hover_clip[0]), "--out", str(used), "--altitude", "9", "--quiet"]
    assert main([*argv, "--appearance", str(out / "appearance.npz")]) == 0
    recalled = memory.recall(9.0).box_px
    objects = [o for f in read_lines(used / "frames.jsonl") for o in f["objects"]]
    w, h = recalled[2:]
    for o in objects:  # Phi of eq. (10) against the box recalled for 9 m
        bw, bh = o["box_px"][2:]
        phi = min(w, bw) / max(w, bw) * min(h, bh) / max(h, bh)
        assert o["box_similarity"] == pytest.approx(phi, abs=1e-4)


def test_the_deck_camera_gives_the_marker_pose(world, tmp_path):
    p = Params()
    up = UpCameraRenderer(
        world, marker_size_m=p.marker.size_m, marker_id=7, dictionary=p.marker.dictionary
    )
    rng = np.random.default_rng(2)
    centre = world.helipad_pose(0.0)[0]
    clip, truths = tmp_path / "up.mp4", []
    with Mp4Writer(clip, 640, 480, fps=FPS) as writer:
        for k in range(6):
            pos = [centre[0] + 0.2, centre[1] - 0.1, centre[2] + 3.0 - 0.3 * k]
            image, truth = up.render(k / FPS, pos, [0.02, -0.03, 0.5], rng)
            writer.write(image, k / FPS)
            truths.append(truth)
    out = tmp_path / "out"
    assert main(["track", str(clip), "--out", str(out), "--camera", "up", "--quiet"]) == 0
    frames = read_lines(out / "frames.jsonl")
    assert len(frames) == 6
    for f, truth in zip(frames, truths, strict=True):
        assert f["marker"]["id"] == 7
        assert f["marker"]["position_camera_m"] == pytest.approx(
            truth.marker_position_cam_m.tolist(), abs=0.05
        )


class _Interrupted(VideoFileSource):
    """A video whose reading is interrupted (Ctrl-C) after ``n`` frames."""

    n = 5

    def __iter__(self):
        for k, frame in enumerate(super().__iter__()):
            if k == self.n:
                raise KeyboardInterrupt
            yield frame


def test_an_interrupted_run_leaves_valid_files(hover_clip, tmp_path):
    source = _Interrupted(hover_clip[0], lambda w, h: default_camera("down", w, h))
    with pytest.raises(KeyboardInterrupt), source:
        run_track(source, tmp_path, TrackOptions(altitude_m=9.0))
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["frames"] == 5
    assert len(read_lines(tmp_path / "frames.jsonl")) == 5
    assert decoded_frames(tmp_path / "track.mp4") == 5


def test_record_writes_one_image_a_frame(hover_clip, tmp_path):
    from mcap.reader import make_reader

    rec = tmp_path / "track.mcap"
    argv = ["track", str(hover_clip[0]), "--out", str(tmp_path), "--altitude", "9"]
    assert main([*argv, "--record", str(rec), "--quiet"]) == 0
    with rec.open("rb") as fh:
        topics = [ch.topic for _, ch, _ in make_reader(fh).iter_messages()]
    assert topics.count("/down_camera/image") == 24
    assert topics.count("/down_camera/saliency") == 24
    assert topics.count("/down_camera/annotations") == 24


def test_bad_inputs_exit_2_naming_them(hover_clip, tmp_path, capsys):
    clip = str(hover_clip[0])
    broken = tmp_path / "broken.mp4"
    broken.write_text("not a video")
    no_alt = write_ulog(tmp_path / "att.ulg", {"vehicle_attitude": (ATTITUDE, [(0, [1, 0, 0, 0])])})
    short = px4_flight(
        np.arange(0.0, 10.0, 0.5),
        north=lambda t: 0,
        east=lambda t: 0,
        altitude=lambda t: 9.0,
        yaw_ned=lambda t: 0.0,
    )
    log = write_ulog(tmp_path / "short.ulg", short)
    bad_memory = tmp_path / "appearance.npz"
    bad_memory.write_bytes(b"PK not a zip")
    cases = [
        ([str(broken), "--altitude", "9"], f"INPUT = {str(broken)!r}: cannot be read as a video"),
        ([clip, "--log", str(no_alt)], f"--log = {str(no_alt)!r}: the log holds no altitude"),
        ([clip, "--log", str(log), "--log-offset", "20"], "--log-offset = 20: the video starts"),
        ([clip], "--altitude / --log: the downward pipeline needs the altitude"),
        ([clip, "--altitude", "9", "--appearance", str(bad_memory)], "--appearance = "),
    ]
    for args, message in cases:
        assert main(["track", *args, "--out", str(tmp_path / "o"), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, err

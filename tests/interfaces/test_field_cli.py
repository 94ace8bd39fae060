"""The field commands: keygen, and uav against a fake PX4 / ArduPilot over signed local UDP."""

from __future__ import annotations

import json
import stat
import threading
import time

import cv2
import numpy as np
import pytest

from saliency_landing.calibration import save_calibration
from saliency_landing.camera import downward_camera
from saliency_landing.cli import main

from .fake_autopilot import HOME_NED_M, FakeAutopilot

KEY = bytes(range(32))


def test_keygen_writes_a_private_key_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "mission.key"
    assert main(["keygen", "--out", str(out)]) == 0
    first = out.read_bytes()
    assert len(first) == 32 and stat.S_IMODE(out.stat().st_mode) == 0o600
    assert main(["keygen", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.strip().endswith("the file exists (use --force to replace it)")
    assert out.read_bytes() == first
    assert main(["keygen", "--out", str(out), "--force"]) == 0
    assert out.read_bytes() != first


@pytest.fixture
def field_files(tmp_path):
    """A key (0600), a down camera's calibration and a folder of three frames."""
    key = tmp_path / "k.key"
    key.write_bytes(KEY)
    key.chmod(0o600)
    cam = downward_camera()
    save_calibration(tmp_path / "cal.yaml", cam)
    frames = tmp_path / "frames"
    frames.mkdir()
    for k in range(3):
        cv2.imwrite(str(frames / f"{k}.png"), np.full((cam.height, cam.width, 3), 90, np.uint8))
    return key, tmp_path / "cal.yaml", frames


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--connect", "udp:1.2.3.4:5"], "--connect = 'udp:1.2.3.4:5': expected udpin:HOST:PORT"),
        (["--sysid", "0"], "--sysid = 0: must be in [1, 255]"),
        (["--setpoint-rate", "5"], "--setpoint-rate = 5: must be in [10, 100]"),
        (["--station-sysid", "1"], "--station-sysid = 1: must differ from --sysid"),
    ],
)
def test_uav_checks_its_options_before_anything_is_sent(field_files, argv, message, capsys):
    key, cal, frames = field_files
    base = ["uav", "--connect", "udpout:127.0.0.1:9", "--camera", str(frames)]
    base += ["--calibration", str(cal), "--signing-key", str(key)]
    assert main(base + argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def _stop_heartbeat_after_takeoff(fake: FakeAutopilot, record: dict) -> None:
    """Silence the fake's heartbeat once it climbed 1.3 m and takes the controller's setpoints."""
    end = time.monotonic() + 20.0
    while time.monotonic() < end:
        climbed = HOME_NED_M[2] - fake.position_ned[2]
        if climbed > 1.3 and fake.setpoints > 10 and fake.target_velocity is not None:
            fake.send_heartbeat = False
            record["silent_from_s"] = time.monotonic()
            return
        time.sleep(0.02)


@pytest.mark.parametrize("flavour", ["px4", "ardupilot"])
def test_uav_flies_its_takeoff_and_stops_on_a_silent_heartbeat(flavour, field_files, tmp_path):
    key, cal, frames = field_files
    record: dict = {}
    with FakeAutopilot(flavour, key=KEY) as fake:
        watcher = threading.Thread(target=_stop_heartbeat_after_takeoff, args=(fake, record))
        watcher.start()
        code = main(
            [
                "uav",
                "--connect",
                fake.uri,
                "--camera",
                str(frames),
                "--calibration",
                str(cal),
                "--signing-key",
                str(key),
                "--out",
                str(tmp_path / "out"),
                "--record",
                str(tmp_path / "flight.mcap"),
            ]
        )
        watcher.join()
        sent = fake.setpoints
        time.sleep(0.3)
        assert fake.setpoints == sent  # nothing after the mission ended
        last_setpoint_s = fake.last_setpoint_s
    assert code == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["outcome"] == "aborted" and summary["safety_stop"] == "heartbeat lost"
    assert summary["reason"].startswith("safety stop: heartbeat lost (last heartbeat 2.0")
    assert summary["flavour"] == flavour
    # the last heartbeat came within 0.1 s before the silence; none of ours 2 s after it
    assert last_setpoint_s - record["silent_from_s"] < 2.0 + 0.1 + 0.1
    assert summary["mavlink"]["rejected_unsigned"] == 0
    assert summary["mavlink"]["sent"]["SET_POSITION_TARGET_LOCAL_NED"] >= 10
    events = [json.loads(line) for line in (tmp_path / "out" / "events.jsonl").open()]
    assert [e["kind"] for e in events if e["kind"] in ("handover", "end")] == ["handover", "end"]
    # The recording: a pose a control tick, the camera's frames, the end as the last log.
    from mcap.reader import make_reader

    with (tmp_path / "flight.mcap").open("rb") as f:
        messages = [(c.topic, m.log_time) for _, c, m in make_reader(f).iter_messages()]
    poses = [t for topic, t in messages if topic == "/uav/pose"]
    assert len(poses) == summary["control_ticks"] and poses == sorted(poses)
    assert sum(topic == "/down_camera/image" for topic, _ in messages) >= 1
    with (tmp_path / "flight.mcap").open("rb") as f:
        logs = [m for _, c, m in make_reader(f).iter_messages(topics=["/log"])]
    assert logs and b"aborted: safety stop: heartbeat lost" in logs[-1].data


def test_station_insecure_warns_at_every_start(field_files, tmp_path, capsys):
    frames = field_files[2]
    from saliency_landing.calibration import save_calibration as save
    from saliency_landing.camera import FisheyeCamera

    up = tmp_path / "up.yaml"
    save(up, FisheyeCamera.from_fov(downward_camera().width, downward_camera().height, 170.0))
    argv = [
        "station",
        "--connect",
        "udpout:127.0.0.1:9",
        "--uav-sysid",
        "1",
        "--camera",
        str(frames),
        "--calibration",
        str(up),
        "--insecure",
        "--duration",
        "0.2",
        "--out",
        str(tmp_path / "st"),
    ]
    for _ in range(2):
        assert main(argv) == 0
        err = capsys.readouterr().err
        assert err.count("warning: insecure link: unsigned MAVLink messages are accepted") == 1
    summary = json.loads((tmp_path / "st" / "summary.json").read_text())
    assert summary["station_frames"] == 0 and summary["mavlink"]["sent"]["HEARTBEAT"] >= 1


def test_station_checks_ids_before_anything_is_sent(field_files, capsys):
    key, cal, frames = field_files
    argv = [
        "station",
        "--connect",
        "udpout:127.0.0.1:9",
        "--uav-sysid",
        "2",
        "--camera",
        str(frames),
        "--calibration",
        str(cal),
        "--signing-key",
        str(key),
    ]
    assert main(argv) == 2
    assert capsys.readouterr().err.strip() == (
        "saliency-landing: error: --uav-sysid = 2: must differ from --sysid"
    )


@pytest.mark.parametrize(
    ("record", "message"),
    [("flight.txt", "must be a file name ending in .mcap"), ("no/such/dir/f.mcap", "not writable")],
)
def test_uav_refuses_a_bad_record_path_before_connecting(
    field_files, tmp_path, capsys, record, message
):
    key, cal, frames = field_files
    argv = ["uav", "--connect", "udpout:127.0.0.1:9", "--camera", str(frames)]
    argv += ["--calibration", str(cal), "--signing-key", str(key), "--out", str(tmp_path / "o")]
    assert main([*argv, "--record", str(tmp_path / record)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--record = " in err[0] and message in err[0]
    assert not (tmp_path / "o").exists()

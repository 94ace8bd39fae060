"""Connection strings, IDs and rates validated; keys; signed links count what they reject."""

from __future__ import annotations

import os
import stat

import pytest

from saliency_landing.errors import ConfigError
from saliency_landing.interfaces.mavlink import (
    Endpoint,
    LinkConfig,
    VehicleConfig,
    open_link,
    parse_uri,
    read_key,
    signing_timestamp,
    write_key,
)

from .spoofer import heartbeat_packet, send_to

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))
T0 = signing_timestamp(1.7e9)


@pytest.mark.parametrize(
    ("uri", "endpoint"),
    [
        ("udpin:0.0.0.0:14540", Endpoint("udpin", host="0.0.0.0", port=14540)),
        ("udpout:127.0.0.1:14550", Endpoint("udpout", host="127.0.0.1", port=14550)),
        ("tcp:px4.local:5760", Endpoint("tcp", host="px4.local", port=5760)),
        ("serial:/dev/ttyACM0:921600", Endpoint("serial", device="/dev/ttyACM0", baud=921600)),
        ("serial:/dev/ttyUSB0", Endpoint("serial", device="/dev/ttyUSB0", baud=57600)),
    ],
)
def test_connection_strings_parse(uri, endpoint):
    assert parse_uri(uri) == endpoint


@pytest.mark.parametrize(
    ("uri", "message"),
    [
        ("14550", "connect = '14550': expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT"),
        ("udp:1.2.3.4:14550", "connect = 'udp:1.2.3.4:14550': expected udpin:HOST:PORT"),
        ("udpin:0.0.0.0:70000", "connect = 'udpin:0.0.0.0:70000': port must be an integer in"),
        ("udpout:127.0.0.1:0", "connect = 'udpout:127.0.0.1:0': port 0 (any free port) is only"),
        ("udpin:bad host:1", "connect = 'udpin:bad host:1': expected udpin:HOST:PORT with a host"),
        ("serial:ttyS0", "connect = 'serial:ttyS0': serial device must be an absolute path"),
        ("serial:/dev/ttyS0:1234", "connect = 'serial:/dev/ttyS0:1234': baud must be one of"),
    ],
)
def test_bad_connection_strings_name_the_value(uri, message):
    with pytest.raises(ConfigError) as info:
        parse_uri(uri)
    assert str(info.value).startswith(message)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"system_id": 0}, "system_id = 0: must be in [1, 255]"),
        ({"component_id": 256}, "component_id = 256: must be in [1, 255]"),
        ({"heartbeat_rate_hz": 0.0}, "heartbeat_rate_hz = 0.0: must be in (0, 50]"),
        ({"uri": "nowhere"}, "uri = 'nowhere': expected"),
    ],
)
def test_link_ids_and_rates_are_checked(kwargs, message):
    with pytest.raises(ConfigError) as info:
        LinkConfig(**{"uri": "udpin:127.0.0.1:0", **kwargs})
    assert str(info.value).startswith(message)


def test_vehicle_rates_are_checked():
    with pytest.raises(ConfigError, match=r"^setpoint_rate_hz = 5.0: must be in \[10, 100\]$"):
        VehicleConfig(setpoint_rate_hz=5.0)
    with pytest.raises(ConfigError, match=r"^target_system = 300: must be in \[1, 255\]$"):
        VehicleConfig(target_system=300)


def test_keygen_writes_32_private_random_bytes(tmp_path):
    a, b = write_key(tmp_path / "a.key"), write_key(tmp_path / "b.key")
    assert stat.S_IMODE(os.stat(a).st_mode) == 0o600
    assert len(read_key(a)) == 32 and read_key(a) != read_key(b)
    with pytest.raises(ConfigError, match="the file exists"):
        write_key(a)


def test_bad_key_files_are_named(tmp_path):
    short = tmp_path / "short.key"
    short.write_bytes(b"x" * 16)
    short.chmod(0o600)
    with pytest.raises(ConfigError, match=r"short.key': must hold exactly 32 bytes, has 16$"):
        read_key(short)
    shared = tmp_path / "shared.key"
    shared.write_bytes(KEY)
    shared.chmod(0o644)
    with pytest.raises(ConfigError, match=r"must be private \(chmod 600\)$"):
        read_key(shared)
    with pytest.raises(ConfigError, match="a key is required unless insecure=True"):
        open_link(LinkConfig(uri="udpin:127.0.0.1:0"), key=None)


def _pair(*, insecure: bool = False, receiver_key: bytes | None = KEY):
    rx = open_link(
        LinkConfig(uri="udpin:127.0.0.1:0", system_id=1, component_id=1, insecure=insecure),
        key=receiver_key,
        timestamp=T0,
    )
    tx = open_link(
        LinkConfig(uri=f"udpout:127.0.0.1:{rx.local_address[1]}", system_id=7, link_id=3),
        key=KEY,
        timestamp=T0 + 100,
    )
    return rx, tx


def _drain(link, want: int) -> list:
    """Messages read until ``want`` packets in all were accepted or rejected (or 2 s pass)."""
    out = []
    for _ in range(80):
        c = link.counters()
        rejected = sum(v for k, v in c.items() if k.startswith("rejected_"))
        if sum(c["received"].values()) + rejected >= want:
            break
        link.wait(0.025)
        out += link.receive()
    return out


def test_signed_messages_pass_and_spoofed_ones_are_rejected_by_reason():
    rx, tx = _pair()
    try:
        msg = tx.mav.heartbeat_encode(18, 8, 0, 0, 4)
        tx.send(msg)
        recorded = bytes(msg.get_msgbuf())
        got = _drain(rx, 1)
        assert [m.get_type() for m in got] == ["HEARTBEAT"] and got[0].get_srcSystem() == 7
        address = rx.local_address
        send_to(address, heartbeat_packet())  # unsigned
        send_to(address, heartbeat_packet(key=OTHER_KEY, timestamp=T0 + 10**6, link_id=3))
        send_to(address, recorded)  # the same packet again
        assert _drain(rx, 4) == []
        c = rx.counters()
        assert (c["rejected_unsigned"], c["rejected_wrong_key"], c["rejected_replayed"]) == (
            1,
            1,
            1,
        )
        assert c["accepted_signed"] == 1 and c["received"] == {"HEARTBEAT": 1}
    finally:
        rx.close()
        tx.close()


def test_a_wrong_key_packet_does_not_block_the_real_stream():
    rx, tx = _pair()
    try:
        far_future = T0 + 10**9
        send_to(
            rx.local_address,
            heartbeat_packet(
                key=OTHER_KEY, timestamp=far_future, link_id=3, system_id=7, component_id=191
            ),
        )
        tx.send(tx.mav.heartbeat_encode(18, 8, 0, 0, 4))
        got = _drain(rx, 2)
        assert [m.get_srcSystem() for m in got] == [7]
        assert rx.counters()["rejected_wrong_key"] == 1
    finally:
        rx.close()
        tx.close()


def test_an_old_new_stream_is_a_replay():
    rx, tx = _pair()
    try:
        stale = T0 - 61 * 100_000  # more than one minute behind the receiver's clock
        send_to(rx.local_address, heartbeat_packet(key=KEY, timestamp=stale, link_id=9))
        assert _drain(rx, 1) == []
        assert rx.counters()["rejected_replayed"] == 1
    finally:
        rx.close()
        tx.close()


def test_insecure_links_accept_unsigned_and_warn(caplog):
    rx, tx = _pair(insecure=True)
    try:
        assert rx.warnings == ["insecure link: unsigned MAVLink messages are accepted (--insecure)"]
        assert "insecure link" in caplog.text
        send_to(rx.local_address, heartbeat_packet(custom_mode=5))
        got = _drain(rx, 1)
        assert [m.custom_mode for m in got] == [5]
        assert rx.counters()["accepted_unsigned"] == 1
        send_to(rx.local_address, heartbeat_packet(key=OTHER_KEY, timestamp=T0 + 5))
        assert _drain(rx, 2) == []
        assert rx.counters()["rejected_wrong_key"] == 1
    finally:
        rx.close()
        tx.close()


def test_counters_list_sent_messages_by_type():
    rx, tx = _pair()
    try:
        for _ in range(3):
            tx.send(tx.mav.heartbeat_encode(18, 8, 0, 0, 4))
        tx.send(tx.mav.timesync_encode(0, 5))
        assert tx.counters()["sent"] == {"HEARTBEAT": 3, "TIMESYNC": 1}
        _drain(rx, 4)
        assert rx.counters()["received"] == {"HEARTBEAT": 3, "TIMESYNC": 1}
    finally:
        rx.close()
        tx.close()

"""Raw MAVLink 2 packets for the signing tests: unsigned, signed with any key, replayed."""

from __future__ import annotations

import socket

from pymavlink.dialects.v20 import ardupilotmega as v20


class _Sink:
    def write(self, data: bytes) -> None:
        pass


def heartbeat_packet(
    *,
    key: bytes | None = None,
    timestamp: int = 0,
    link_id: int = 0,
    system_id: int = 1,
    component_id: int = 1,
    custom_mode: int = 0,
) -> bytes:
    """One HEARTBEAT packet from ``system_id``/``component_id``, signed when ``key`` is given."""
    mav = v20.MAVLink(_Sink(), srcSystem=system_id, srcComponent=component_id)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = timestamp
    msg = mav.heartbeat_encode(2, 12, 1, custom_mode, 4)
    return bytes(msg.pack(mav))


def send_to(address: tuple[str, int], *packets: bytes) -> None:
    """Send each packet as one UDP datagram to ``address``."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        for packet in packets:
            sock.sendto(packet, address)


def spoof_packets(key: bytes | None) -> list[bytes]:
    """A LANDING_TARGET (MAV_FRAME_LOCAL_NED, 40 m away) and a position setpoint (50, 50,
    -20 NED) from the station's ids (2, 191), unsigned or signed with ``key``."""
    mav = v20.MAVLink(_Sink(), srcSystem=2, srcComponent=191)
    if key is not None:
        mav.signing.secret_key, mav.signing.sign_outgoing = key, True
        mav.signing.link_id, mav.signing.timestamp = 9, 2**40
    lt = mav.landing_target_encode(0, 0, 1, 0, 0, 5.0, 0, 0, 40.0, 40.0, -1.0, (1, 0, 0, 0), 2, 1)
    mask = 0b110111111000  # position only
    sp = mav.set_position_target_local_ned_encode(
        0, 1, 1, 1, mask, 50.0, 50.0, -20.0, 0, 0, 0, 0, 0, 0, 0, 0
    )
    return [bytes(m.pack(mav)) for m in (lt, sp)]


def free_port_pair() -> int:
    """A UDP port P with P and P + 1 free on 127.0.0.1."""
    for _ in range(50):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as first:
            first.bind(("127.0.0.1", 0))
            port = first.getsockname()[1]
        if port >= 65534:
            continue
        try:
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as second:
                second.bind(("127.0.0.1", port + 1))
        except OSError:
            continue
        return port
    raise RuntimeError("no free pair of UDP ports on 127.0.0.1")

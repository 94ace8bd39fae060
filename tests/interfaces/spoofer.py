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

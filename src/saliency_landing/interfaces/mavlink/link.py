"""A MAVLink 2 link over pymavlink: connection strings validated, signing, per-type counters.

:func:`parse_uri` checks a connection string before anything opens; :class:`LinkConfig`
holds the link's identity and rates (validated like every parameter: ``name = value:
expectation``); :func:`open_link` opens the pymavlink connection and returns a
:class:`MavlinkLink`, which sends and receives pymavlink message objects and counts them.
Only MAVLink 2 packets are accepted; signing is :class:`~.signing.SigningGuard`'s.
"""

from __future__ import annotations

import logging
import re
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from ...config import param, validate
from ...errors import ConfigError
from .signing import SigningGuard, signing_timestamp

LOG = logging.getLogger(__name__)

URI_FORMS = (
    "udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT or serial:DEVICE[:BAUD]"
)
_HOST = re.compile(r"^(?:[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)(?:\.[A-Za-z0-9-]{1,63})*$")
_BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 921600, 1500000, 3000000)
INSECURE_WARNING = "insecure link: unsigned MAVLink messages are accepted (--insecure)"


@dataclass(frozen=True)
class Endpoint:
    """A parsed connection string: ``kind`` and either ``host``/``port`` or ``device``/``baud``."""

    kind: Literal["udpin", "udpout", "tcp", "tcpin", "serial"]
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 57600

    @property
    def pymavlink_device(self) -> str:
        """The device string ``mavutil.mavlink_connection`` takes."""
        if self.kind == "serial":
            return self.device
        return f"{self.kind}:{self.host}:{self.port}"


def parse_uri(uri: Any, *, name: str = "connect") -> Endpoint:
    """Parse and check a connection string; a ConfigError names ``name`` and the value."""

    def bad(expectation: str = f"expected {URI_FORMS}"):
        return ConfigError(f"{name} = {uri!r}: {expectation}")

    if not isinstance(uri, str) or ":" not in uri:
        raise bad()
    kind, _, rest = uri.partition(":")
    if kind == "serial":
        device, _, baud_text = rest.partition(":")
        if not device.startswith("/") and not re.fullmatch(r"COM\d+", device):
            raise bad("serial device must be an absolute path or COMn")
        if not baud_text:
            return Endpoint("serial", device=device)
        if not baud_text.isdigit() or int(baud_text) not in _BAUDS:
            raise bad(f"baud must be one of {', '.join(map(str, _BAUDS))}")
        return Endpoint("serial", device=device, baud=int(baud_text))
    if kind not in ("udpin", "udpout", "tcp", "tcpin"):
        raise bad()
    host, sep, port_text = rest.rpartition(":")
    if not sep or not host or not _HOST.match(host):
        raise bad(f"expected {kind}:HOST:PORT with a host name or IPv4 address")
    if not port_text.isdigit() or not 0 <= int(port_text) <= 65535:
        raise bad("port must be an integer in [0, 65535]")
    port = int(port_text)
    if port == 0 and kind not in ("udpin", "tcpin"):
        raise bad("port 0 (any free port) is only for udpin/tcpin")
    return Endpoint(kind, host=host, port=port)  # type: ignore[arg-type]


@dataclass(frozen=True)
class LinkConfig:
    """One MAVLink link's identity, rates and security."""

    uri: str  #: connection string (see ``URI_FORMS``)
    system_id: int = param(1, ge=1, le=255, doc="our MAVLink system id")
    component_id: int = param(191, ge=1, le=255, doc="our component id (191 = onboard computer)")
    link_id: int = param(1, ge=0, le=255, doc="the signing link id of our packets")
    heartbeat_rate_hz: float = param(1.0, gt=0, le=50, unit="Hz", doc="our HEARTBEAT rate")
    insecure: bool = param(False, doc="accept unsigned packets (and sign none without a key)")

    def __post_init__(self):
        validate(self)
        parse_uri(self.uri, name="uri")
        if not isinstance(self.insecure, bool):
            raise ConfigError(f"insecure = {self.insecure!r}: must be true or false")

    @property
    def endpoint(self) -> Endpoint:
        return parse_uri(self.uri, name="uri")


def _mavlink2(conn: Any, config: LinkConfig) -> Any:
    """Give a mavutil connection a MAVLink 2 protocol object (no global environment switch)."""
    from pymavlink.dialects.v20 import ardupilotmega

    mav = ardupilotmega.MAVLink(conn, srcSystem=config.system_id, srcComponent=config.component_id)
    mav.robust_parsing = True
    conn.mav = mav
    conn.WIRE_PROTOCOL_VERSION = "2.0"  # so mavutil never swaps the protocol object
    return mav


def open_link(
    config: LinkConfig,
    *,
    key: bytes | None = None,
    clock: Callable[[], float] = time.monotonic,
    timestamp: int | None = None,
) -> MavlinkLink:
    """Open ``config.uri`` as a signed MAVLink 2 link (``key``: 32 bytes; None only if insecure).

    ``timestamp`` is the first signing timestamp (10-microsecond ticks since 2015); by default
    it is read from the wall clock here, at the edge, as MAVLink signing requires.
    ``clock`` is the monotonic clock (seconds) the link stamps receipts with.
    """
    guard = SigningGuard(key, allow_unsigned=config.insecure)
    endpoint = config.endpoint
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(
        endpoint.pymavlink_device,
        baud=endpoint.baud,
        source_system=config.system_id,
        source_component=config.component_id,
        autoreconnect=endpoint.kind == "tcp",
    )
    mav = _mavlink2(conn, config)
    first = signing_timestamp(time.time()) if timestamp is None else timestamp
    guard.install(mav, link_id=config.link_id, timestamp=first)
    link = MavlinkLink(conn, guard, config, clock)
    if config.insecure:
        LOG.warning(INSECURE_WARNING)
        link.warnings.append(INSECURE_WARNING)
    return link


class MavlinkLink:
    """A MAVLink 2 connection: send and receive pymavlink messages, counted by type."""

    def __init__(self, conn: Any, guard: SigningGuard, config: LinkConfig, clock: Callable):
        self._conn = conn
        self.guard = guard
        self.config = config
        self.clock = clock
        self.sent: Counter[str] = Counter()
        self.received: Counter[str] = Counter()
        self.rejected_mavlink1 = 0
        self.bad_data = 0
        self.warnings: list[str] = []
        #: accepted messages per source ``(system id, component id)``
        self.received_from: Counter[tuple[int, int]] = Counter()
        self.forwarded = 0  #: packets written as given (:meth:`forward`)
        self._held: deque[Any] = deque()

    @property
    def mav(self) -> Any:
        """The pymavlink ``MAVLink`` object: its ``*_encode`` methods build messages."""
        return self._conn.mav

    @property
    def local_address(self) -> tuple[str, int] | None:
        """The (host, port) our UDP socket is bound to, or None for other transports."""
        sock = getattr(self._conn, "port", None)
        return sock.getsockname() if hasattr(sock, "getsockname") else None

    def send(self, message: Any) -> None:
        """Send one pymavlink message (signed when the link has a key)."""
        self._conn.mav.send(message)
        self.sent[message.get_type()] += 1

    @property
    def total_sent(self) -> int:
        """Packets written: sent (all types) and forwarded."""
        return sum(self.sent.values()) + self.forwarded

    def pack(self, message: Any) -> bytes:
        """One message as our packet (signed when the link has a key), not sent: the bytes
        another link :meth:`forward` s, as a radio repeats a vehicle's packets."""
        mav = self._conn.mav
        packet = bytes(message.pack(mav))
        mav.seq = (mav.seq + 1) % 256
        return packet

    def forward(self, packet: bytes) -> None:
        """Write a packed MAVLink packet (another system's, signature intact) as it is."""
        self._conn.write(packet)
        self.forwarded += 1

    def prefetch(self, ready: Callable[[], bool], timeout_s: float = 5.0) -> bool:
        """Read accepted messages ahead (:meth:`receive` returns them first) until ``ready()``
        holds; False if ``timeout_s`` seconds of the monotonic clock pass first."""
        deadline = time.monotonic() + timeout_s
        while not ready():
            got = self._read(1000)
            self._held.extend(got)
            if not got:
                if time.monotonic() >= deadline:
                    return False
                self.wait(0.01)
        return True

    def receive(self, limit: int = 1000) -> list[Any]:
        """Every accepted message waiting on the link (non-blocking), oldest first."""
        out = list(self._held)
        self._held.clear()
        return out + self._read(limit)

    def _read(self, limit: int) -> list[Any]:
        out = []
        for _ in range(limit):
            msg = self._conn.recv_msg()
            if msg is None:
                break
            kind = msg.get_type()
            if kind == "BAD_DATA":
                if "signature" not in str(getattr(msg, "reason", "")).lower():
                    self.bad_data += 1
                continue
            if msg.get_msgbuf()[0] != 0xFD:
                self.rejected_mavlink1 += 1
                continue
            self.received[kind] += 1
            self.received_from[(msg.get_srcSystem(), msg.get_srcComponent())] += 1
            out.append(msg)
        return out

    def wait(self, timeout_s: float) -> bool:
        """Block up to ``timeout_s`` seconds for incoming data; True if some is waiting."""
        return bool(self._conn.select(max(0.0, timeout_s)))

    def counters(self) -> dict[str, Any]:
        """Messages sent and received per type and rejections by reason (the summary block)."""
        out: dict[str, Any] = {
            "sent": dict(sorted(self.sent.items())),
            "received": dict(sorted(self.received.items())),
        }
        out.update(self.guard.counters())
        out["rejected_mavlink1"] = self.rejected_mavlink1
        out["bad_data"] = self.bad_data
        if self.forwarded:
            out["forwarded"] = self.forwarded
        return out

    def close(self) -> None:
        self._conn.close()

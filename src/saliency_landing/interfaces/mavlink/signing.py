"""MAVLink 2 message signing: the 32-byte key file, and incoming signatures checked by reason.

A signed MAVLink 2 packet ends with a 13-byte block: link id (1 byte), a 48-bit timestamp
in units of 10 microseconds since 2015-01-01 00:00 UTC, and the first 6 bytes of
``SHA-256(key + packet up to and including the timestamp)`` (MAVLink signing spec).
:class:`SigningGuard` takes over pymavlink's per-packet check so that every rejection is
counted by its reason:

* ``unsigned``: no signature block (accepted only with ``allow_unsigned``);
* ``wrong_key``: the signature does not match the key;
* ``replayed``: a good signature whose timestamp is not newer than the last one of its
  stream (link id, system id, component id), or a new stream more than one minute older
  than the local timestamp.

The signature is checked before the timestamp, so a packet with a wrong key never moves
a stream's timestamp forward.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
from pathlib import Path
from typing import Any

from ...errors import ConfigError

KEY_BYTES = 32  #: a MAVLink 2 secret key is 32 bytes
SIGNATURE_BLOCK_BYTES = 13  #: link id + 6-byte timestamp + 6-byte signature
EPOCH_2015_UNIX_S = 1420070400  #: the signing timestamps' epoch, Unix seconds
TICKS_PER_S = 100_000  #: signing timestamps count 10-microsecond ticks
NEW_STREAM_WINDOW_TICKS = 60 * TICKS_PER_S  #: a new stream may lag the local time by 1 minute
REJECT_REASONS = ("unsigned", "wrong_key", "replayed")


def write_key(path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Write 32 random bytes (``secrets``) to ``path`` with mode 0600; return the path."""
    out = Path(path)
    if out.exists() and not overwrite:
        raise ConfigError(f"out = {str(out)!r}: the file exists (refusing to overwrite a key)")
    flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC
    fd = os.open(out, flags, 0o600)
    try:
        os.write(fd, secrets.token_bytes(KEY_BYTES))
    finally:
        os.close(fd)
    os.chmod(out, 0o600)
    return out


def read_key(path: str | os.PathLike) -> bytes:
    """The 32-byte key in ``path``; a ConfigError names the file if it is missing or malformed."""
    src = Path(path)
    try:
        data = src.read_bytes()
    except OSError as exc:
        raise ConfigError(f"signing_key = {str(src)!r}: cannot read ({exc.strerror})") from None
    if len(data) != KEY_BYTES:
        raise ConfigError(
            f"signing_key = {str(src)!r}: must hold exactly {KEY_BYTES} bytes, has {len(data)}"
        )
    if src.stat().st_mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise ConfigError(f"signing_key = {str(src)!r}: must be private (chmod 600)")
    return data


def signing_timestamp(unix_time_s: float) -> int:
    """The signing timestamp (10-microsecond ticks since 2015-01-01) of a Unix time."""
    return max(0, int((unix_time_s - EPOCH_2015_UNIX_S) * TICKS_PER_S))


def _check_int(name: str, value: Any, lo: int, hi: int) -> None:
    ok = isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi
    if not ok:
        raise ConfigError(f"{name} = {value!r}: must be an integer in [{lo}, {hi}]")


class SigningGuard:
    """Signs outgoing packets and checks incoming ones, counting rejections by reason."""

    def __init__(self, key: bytes | None, *, allow_unsigned: bool = False):
        if key is not None and (not isinstance(key, bytes) or len(key) != KEY_BYTES):
            size = len(key) if isinstance(key, bytes) else type(key).__name__
            raise ConfigError(f"signing_key = <{size} bytes>: must be {KEY_BYTES} bytes")
        if key is None and not allow_unsigned:
            raise ConfigError("signing_key = None: a key is required unless insecure=True")
        self._key = key
        self.allow_unsigned = allow_unsigned
        self._streams: dict[tuple[int, int, int], int] = {}
        self._failed = False
        self._mav: Any = None
        self.rejected = dict.fromkeys(REJECT_REASONS, 0)
        self.accepted_signed = 0
        self.accepted_unsigned = 0

    @property
    def signs(self) -> bool:
        """Whether outgoing packets are signed (a key is set)."""
        return self._key is not None

    def install(self, mav: Any, *, link_id: int, timestamp: int) -> None:
        """Take over the signing of a pymavlink ``MAVLink`` object (MAVLink 2)."""
        _check_int("link_id", link_id, 0, 255)
        _check_int("signing_timestamp", timestamp, 0, 2**48 - 1)
        self._mav = mav
        if self._key is None:
            mav.signing.secret_key = None
            mav.signing.sign_outgoing = False
            return
        mav.signing.secret_key = self._key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = timestamp
        mav.signing.allow_unsigned_callback = self._unsigned_callback
        # pymavlink calls self.check_signature(msgbuf, system, component) for signed packets.
        mav.check_signature = self._check_signature

    @property
    def local_timestamp(self) -> int:
        """The next outgoing signing timestamp (10-microsecond ticks since 2015)."""
        return int(self._mav.signing.timestamp) if self._mav is not None else 0

    def _check_signature(self, msgbuf: bytearray, system_id: int, component_id: int) -> bool:
        link_id = msgbuf[-13]
        timestamp = int.from_bytes(bytes(msgbuf[-12:-6]), "little")
        digest = hashlib.sha256(self._key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
            return self._reject("wrong_key")
        stream = (link_id, system_id, component_id)
        last = self._streams.get(stream)
        local = self._mav.signing.timestamp
        if (last is not None and timestamp <= last) or (
            last is None and timestamp + NEW_STREAM_WINDOW_TICKS < local
        ):
            return self._reject("replayed")
        self._streams[stream] = timestamp
        self._mav.signing.timestamp = max(local, timestamp)
        self.accepted_signed += 1
        return True

    def _reject(self, reason: str) -> bool:
        self.rejected[reason] += 1
        self._failed = True
        return False

    def _unsigned_callback(self, mav: Any, msg_id: int) -> bool:
        # pymavlink asks this after a failed signature too: those are already counted.
        if self._failed:
            self._failed = False
            return False
        if self.allow_unsigned:
            self.accepted_unsigned += 1
            return True
        self.rejected["unsigned"] += 1
        return False

    def counters(self) -> dict[str, int]:
        """Accepted and rejected packet counts: ``rejected_<reason>``, ``accepted_*``."""
        out = {f"rejected_{r}": n for r, n in self.rejected.items()}
        out["accepted_signed"] = self.accepted_signed
        out["accepted_unsigned"] = self.accepted_unsigned
        return out

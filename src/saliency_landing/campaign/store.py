"""A campaign folder on disk: its ``run.json`` manifest and its JSON-lines files, resumable."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from .task import jsonable


def dumps(obj: Any) -> str:
    """Canonical JSON of ``obj`` (sorted keys, no NaN): how every line and manifest is written."""
    return json.dumps(obj, sort_keys=True, allow_nan=False)


def scenario_digest(scenario: Any) -> str:
    """16 hex digits of the SHA-256 of ``repr(scenario)``: ties a folder to its scenario."""
    return hashlib.sha256(repr(scenario).encode()).hexdigest()[:16]


def read_jsonl(path: Path, *, repair: bool = True) -> list[dict[str, Any]]:
    """The lines of ``path`` (none if it does not exist), parsed.

    A torn last line (no newline: killed mid-write) is cut off the file, or with
    ``repair=False`` (a campaign may still be writing it) skipped. A line in the middle
    that is not JSON raises :class:`ConfigError` naming the file and the line number.
    """
    if not path.exists():
        return []
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    if repair and end < len(data):
        with path.open("r+b") as fh:
            fh.truncate(end)
    out = []
    for k, raw in enumerate(data[:end].splitlines(), start=1):
        if not raw.strip():
            continue
        try:
            out.append(json.loads(raw))
        except json.JSONDecodeError:
            raise ConfigError(
                f"{path} line {k}: not valid JSON; fix or delete the line to resume"
            ) from None
    return out


def read_manifest(manifest: Path) -> Any:
    """The parsed ``run.json``; :class:`ConfigError` if it is not JSON."""
    try:
        return json.loads(manifest.read_text(encoding="utf-8"))
    except json.JSONDecodeError:
        raise ConfigError(f"{manifest}: not valid JSON") from None


class MissionLog:
    """One campaign folder: its manifest, ``missions.jsonl`` and ``timings.jsonl``.

    ``identity`` (JSON-friendly) says what the folder holds; opening a folder that holds
    another campaign raises :class:`ConfigError` naming the first differing key.
    """

    def __init__(self, directory: str | Path, identity: Mapping[str, Any]):
        self.directory = Path(directory)
        self.identity = identity
        self.path = self.directory / "missions.jsonl"
        self.timings_path = self.directory / "timings.jsonl"
        self.lines: dict[int, dict[str, Any]] = {}
        self.wall_times: dict[int, float] = {}

    def open(self) -> MissionLog:
        """Create or check the folder and load the finished missions (repairing a torn tail)."""
        claim_folder(self.directory, self.identity, "campaign")
        for row in read_jsonl(self.timings_path):
            self.wall_times[int(row["index"])] = float(row["wall_time_s"])
        for line in read_jsonl(self.path):
            self.lines.setdefault(int(line["index"]), line)
        return self

    def append(self, line: Mapping[str, Any], timing: Mapping[str, Any]) -> None:
        """Record one finished mission: its timings first, then its line (flushed)."""
        index = int(line["index"])
        with self.timings_path.open("a", encoding="utf-8") as fh:
            fh.write(dumps({**timing, "index": index}) + "\n")
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(dumps(line) + "\n")
            fh.flush()
        self.lines.setdefault(index, dict(line))
        self.wall_times[index] = float(timing["wall_time_s"])

    def repair(self) -> None:
        """Cut a torn last line (after an interrupted write)."""
        read_jsonl(self.timings_path)
        read_jsonl(self.path)

    def select(self, indices: Iterable[int]) -> list[dict[str, Any]]:
        """The finished lines among ``indices``, in index order."""
        return [self.lines[i] for i in sorted(indices) if i in self.lines]


def claim_folder(directory: Path, identity: Mapping[str, Any], what: str) -> None:
    """Create ``directory`` and its ``run.json`` manifest, or check that the manifest there
    is ``identity``; else raise :class:`ConfigError` naming the first differing key."""
    manifest = directory / "run.json"
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"out = {str(directory)!r}: cannot create ({exc.strerror})") from None
    identity = json.loads(dumps(jsonable(identity)))
    if not manifest.exists():
        manifest.write_text(dumps(identity) + "\n", encoding="utf-8")
        return
    difference = _first_difference(read_manifest(manifest), identity)
    if difference is not None:
        key, old, new = difference
        raise ConfigError(
            f"out = {str(directory)!r}: holds a {what} with {key} = {_brief(old)}, "
            f"not {_brief(new)}; choose another folder or delete it"
        )


def _first_difference(old: Any, new: Any, path: str = "") -> tuple[str, Any, Any] | None:
    """The first key path (sorted order) where two JSON values differ, with both values."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new)):
            found = _first_difference(old.get(key), new.get(key), f"{path}.{key}" if path else key)
            if found is not None:
                return found
        return None
    return None if old == new else (path, old, new)


def _brief(value: Any) -> str:
    """``value`` as JSON, cut to 60 characters."""
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 60 else text[:57] + "..."

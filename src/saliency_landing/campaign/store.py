"""A campaign folder on disk: its ``run.json`` manifest and its JSON-lines files, resumable."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..errors import ConfigError, OutputError
from .seeds import MAX_MISSIONS, mission_seeds
from .task import jsonable


def output_error(path: Path, exc: OSError) -> OutputError:
    """The :class:`OutputError` of a failed write to ``path``."""
    return OutputError(
        f"{path}: cannot write ({exc.strerror or exc}); the finished missions are kept: "
        "make room and run the same command again to resume"
    )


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
        except (json.JSONDecodeError, UnicodeDecodeError, RecursionError):
            raise ConfigError(
                f"{path} line {k}: not valid JSON; fix or delete the line to resume"
            ) from None
    return out


def read_manifest(manifest: Path) -> Any:
    """The parsed ``run.json``; :class:`ConfigError` if it is not JSON."""
    try:
        return json.loads(manifest.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError):
        raise ConfigError(f"{manifest}: not valid JSON") from None


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def checked_row(path: Path, k: int, row: Any, keys: Mapping[str, str]) -> dict[str, Any]:
    """Line ``k`` of ``path`` if it is an object whose ``keys`` are of their kind (``"index"``:
    an integer in [0, MAX_MISSIONS), ``"int"``, ``"number"``); else :class:`ConfigError`."""
    where = f"{path} line {k}"
    if not isinstance(row, dict):
        raise ConfigError(f"{where} = {_brief(row)}: must be a JSON object; fix or delete it")
    for key, kind in keys.items():
        value = row.get(key)
        if kind == "number":
            ok = isinstance(value, int | float) and not isinstance(value, bool)
        else:
            ok = _is_int(value) and (kind != "index" or 0 <= value < MAX_MISSIONS)
        if not ok:
            expect = {"index": f"an integer in [0, {MAX_MISSIONS})", "int": "an integer"}
            raise ConfigError(
                f"{where}: {key} = {_brief(value) if key in row else 'missing'}: must be "
                f"{expect.get(kind, 'a number')}; fix or delete the line to resume"
            )
    return row


def read_rows(path: Path, keys: Mapping[str, str], *, repair: bool = True) -> list[dict]:
    """:func:`read_jsonl` with every line checked by :func:`checked_row`."""
    return [
        checked_row(path, k, row, keys) for k, row in enumerate(read_jsonl(path, repair=repair), 1)
    ]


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
        """Check the folder (nothing is written but a torn tail cut) and load the finished
        missions; each line must be of this campaign (its seed, :func:`check_seeds`)."""
        check_folder(self.directory, self.identity, "campaign")
        for row in read_rows(self.timings_path, {"index": "index", "wall_time_s": "number"}):
            self.wall_times[row["index"]] = float(row["wall_time_s"])
        lines = read_rows(self.path, {"index": "index", "seed": "int"})
        check_seeds(self.path, lines, self.identity.get("seed"))
        for line in lines:
            self.lines.setdefault(line["index"], line)
        return self

    def claim(self) -> None:
        """Create the folder and its ``run.json`` (once the missions are about to run)."""
        claim_folder(self.directory, self.identity, "campaign")

    def append(self, line: Mapping[str, Any], timing: Mapping[str, Any]) -> None:
        """Record one finished mission: its timings first, then its line (flushed);
        :class:`OutputError` if the disk refuses it."""
        index = int(line["index"])
        try:
            with self.timings_path.open("a", encoding="utf-8") as fh:
                fh.write(dumps({**timing, "index": index}) + "\n")
        except OSError as exc:
            raise output_error(self.timings_path, exc) from None
        try:
            with self.path.open("a", encoding="utf-8") as fh:
                fh.write(dumps(line) + "\n")
                fh.flush()
        except OSError as exc:
            raise output_error(self.path, exc) from None
        self.lines.setdefault(index, dict(line))
        self.wall_times[index] = float(timing["wall_time_s"])

    def repair(self) -> None:
        """Cut a torn last line (after an interrupted write)."""
        read_jsonl(self.timings_path)
        read_jsonl(self.path)

    def select(self, indices: Iterable[int]) -> list[dict[str, Any]]:
        """The finished lines among ``indices``, in index order."""
        return [self.lines[i] for i in sorted(indices) if i in self.lines]


def check_seeds(path: Path, lines: list[dict[str, Any]], seed: Any) -> None:
    """:class:`ConfigError` unless each line's ``seed`` is its index's seed in campaign ``seed``
    (lines of another campaign's folder must not be mixed in); no check without a seed."""
    if not (_is_int(seed) and seed >= 0) or not lines:
        return
    expected = mission_seeds(seed, max(line["index"] for line in lines) + 1)
    for line in lines:
        if line["seed"] != expected[line["index"]]:
            raise ConfigError(
                f"{path}: mission {line['index']} has seed = {line['seed']}, not "
                f"{expected[line['index']]} of campaign seed {seed}: the file holds another "
                "campaign's missions; choose another folder or delete it"
            )


def check_folder(directory: Path, identity: Mapping[str, Any], what: str) -> None:
    """:class:`ConfigError` naming the first differing key unless ``directory`` is new, has
    no ``run.json`` or one that is ``identity``; writes nothing."""
    manifest = directory / "run.json"
    if directory.exists() and not directory.is_dir():
        raise ConfigError(f"out = {str(directory)!r}: is a file, not a folder")
    if not manifest.is_file():
        return
    identity = json.loads(dumps(jsonable(identity)))
    difference = _first_difference(read_manifest(manifest), identity)
    if difference is not None:
        key, old, new = difference
        raise ConfigError(
            f"out = {str(directory)!r}: holds a {what} with {key} = {_brief(old)}, "
            f"not {_brief(new)}; choose another folder or delete it"
        )


def claim_folder(directory: Path, identity: Mapping[str, Any], what: str) -> None:
    """Create ``directory`` and its ``run.json`` manifest, or check that the manifest there
    is ``identity`` (:func:`check_folder`)."""
    check_folder(directory, identity, what)
    manifest = directory / "run.json"
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"out = {str(directory)!r}: cannot create ({exc.strerror})") from None
    if not manifest.is_file():
        try:
            manifest.write_text(dumps(jsonable(identity)) + "\n", encoding="utf-8")
        except OSError as exc:
            manifest.unlink(missing_ok=True)
            raise output_error(manifest, exc) from None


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
    try:
        text = json.dumps(value, sort_keys=True)
    except (TypeError, ValueError, RecursionError):
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."

"""Building parameter dataclasses from mappings and TOML files, and writing them as TOML."""

from __future__ import annotations

import dataclasses
import re
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from ..errors import ConfigError
from .declare import brief, type_name
from .params import Params

#: A key written as it is in messages; any other is quoted (``repr``).
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]{1,40}")


def _convert_union(value: Any, args: tuple[Any, ...], path: str, error: type[Exception]) -> Any:
    if value is None and type(None) in args:
        return None
    last: Exception | None = None
    for arg in args:
        if arg is type(None):
            continue
        try:
            return _convert(value, arg, path, error)
        except error as exc:  # try the next alternative
            last = exc
    assert last is not None
    raise last


def _convert_sequence(value: Any, tp: Any, path: str, error: type[Exception]) -> tuple:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if not isinstance(value, list | tuple):
        raise error(f"{path} = {brief(value)}: must be an array")
    if origin is tuple and args and args[-1] is not Ellipsis:
        if len(value) != len(args):
            raise error(f"{path} = {brief(value)}: must have {len(args)} elements")
        return tuple(
            _convert(v, a, f"{path}[{k}]", error)
            for k, (v, a) in enumerate(zip(value, args, strict=True))
        )
    inner = args[0] if args else Any
    return tuple(_convert(v, inner, f"{path}[{k}]", error) for k, v in enumerate(value))


def _convert_scalar(value: Any, tp: Any, path: str, error: type[Exception]) -> Any:
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise error(f"{path} = {brief(value)}: must be a number")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise error(f"{path} = {brief(value)}: must be an integer")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise error(f"{path} = {brief(value)}: must be true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise error(f"{path} = {brief(value)}: must be a string")
        return value
    raise error(f"{path}: unsupported type {type_name(tp)}")  # pragma: no cover


def _convert(value: Any, tp: Any, path: str, error: type[Exception]) -> Any:
    """Check ``value`` against the annotation ``tp`` and convert lists to tuples."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise error(f"{path} = {brief(value)}: must be a table")
        return from_mapping(tp, value, path=path, error=error)
    if origin in (typing.Union, types.UnionType):
        return _convert_union(value, typing.get_args(tp), path, error)
    if origin is Literal:
        args = typing.get_args(tp)
        if value not in args:
            raise error(
                f"{path} = {brief(value)}: must be one of {', '.join(repr(a) for a in args)}"
            )
        return value
    if origin in (tuple, list):
        return _convert_sequence(value, tp, path, error)
    return _convert_scalar(value, tp, path, error)


def from_mapping(
    cls: type, data: Mapping[str, Any], *, path: str = "", error: type[Exception] = ConfigError
):
    """Build the dataclass ``cls`` from ``data``, naming the full key path in every error.

    Unknown keys, wrong types and the range checks of each dataclass's ``__post_init__``
    raise ``error`` whose message starts with the key path (``target.speed_mps = -1: ...``).
    Lists become tuples; missing keys take the dataclass defaults.
    """
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    prefix = f"{path}." if path else ""
    for key in data:
        if key not in names:
            shown = key if _BARE_KEY.fullmatch(str(key)) else brief(key, 40)
            raise error(
                f"{prefix}{shown}: unknown key (expected one of: {', '.join(sorted(names))})"
            )
    kwargs = {
        key: _convert(value, hints[key], f"{prefix}{key}", error) for key, value in data.items()
    }
    try:
        return cls(**kwargs)
    except error as exc:
        msg = str(exc)
        # __post_init__ names the bare field; prefix it with the section path.
        if path and not msg.startswith(prefix):
            raise error(f"{prefix}{msg}") from None
        raise


def to_dict(obj: Any) -> Any:
    """A dataclass as a TOML/JSON-friendly nested dict (tuples become lists)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple | list):
        return [to_dict(v) for v in obj]
    return obj


def read_toml(path: str | Path, error: type[Exception] = ConfigError) -> dict[str, Any]:
    """Read a TOML file, turning I/O and syntax errors into ``error`` naming the file."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise error(f"{p}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{p}: not valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        raise error(
            f"{p}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at offset {exc.start})"
        ) from None
    except RecursionError:
        raise error(f"{p}: not valid TOML (arrays or tables nested too deeply)") from None
    except IsADirectoryError:
        raise error(f"{p}: is a folder, not a file") from None
    except OSError as exc:
        raise error(f"{p}: cannot read ({exc.strerror})") from None


def params_from_dict(data: Mapping[str, Any]) -> Params:
    """Validated :class:`Params` from a nested mapping (missing keys keep the defaults)."""
    return from_mapping(Params, data, path="", error=ConfigError)


def load_params(path: str | Path | None) -> Params:
    """Load a parameter TOML file; ``None`` gives the defaults.

    ``[helipad] template`` is a path relative to the file's folder; it is made absolute
    and must name an existing file.
    """
    if path is None:
        return Params()
    data = read_toml(path)
    helipad = data.get("helipad")
    if isinstance(helipad, Mapping) and isinstance(helipad.get("template"), str):
        given = helipad["template"]
        resolved = (Path(path).parent / Path(given).expanduser()).resolve()
        if not resolved.is_file():
            raise ConfigError(f"helipad.template = {given!r}: no such file ({resolved})")
        data = {**data, "helipad": {**helipad, "template": str(resolved)}}
    return params_from_dict(data)


def dump_params_toml(params: Params) -> str:
    """Serialise parameters as TOML that :func:`load_params` reads back to an equal object."""
    lines: list[str] = []
    for section, values in to_dict(params).items():
        lines.append(f"[{section}]")
        for key, value in values.items():
            if value is not None:  # TOML has no null: a missing key is the default
                lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    """One TOML value: bool, string, float (``repr``, exact), array or integer."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return str(value)

"""Parameter declarations (default, unit, range, the paper's value) and the one validator.

Each field of a parameter dataclass is declared with :func:`param`, which stores a
:class:`Declaration` in the field's metadata. :func:`validate` checks every declared
field of an instance against its declaration, with one message style:
``"<name> = <value>: <expectation>"`` (``"must be > 0"``, ``"must be in [0, 1]"``, ...).
Rules between fields that no range expresses stay as named checks next to their class.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import types
import typing
from dataclasses import dataclass
from typing import Any, Literal

from ..errors import ConfigError

#: The key of the :class:`Declaration` in a field's ``metadata``.
DECLARATION_KEY = "saliency_landing.declaration"


class _Missing:
    """The marker of a value the paper does not set."""

    def __repr__(self) -> str:
        return "MISSING"


#: No value: the paper does not set this parameter.
MISSING: Any = _Missing()


# --------------------------------------------------------------------------- check helpers


def brief(value: Any, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters (``...`` marks a cut), for one-line errors."""
    try:
        text = repr(value)
    except RecursionError:
        text = f"<a {type(value).__name__} nested too deeply>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check(
    cond: bool, name: str, value: Any, expectation: str, error: type[Exception] = ConfigError
):
    """Raise ``error`` with ``"<name> = <value>: <expectation>"`` unless ``cond`` holds."""
    if not cond:
        raise error(f"{name} = {brief(value)}: {expectation}")


def _is_finite_number(value: Any) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


def check_finite(name: str, value: float, error: type[Exception] = ConfigError) -> None:
    """Raise ``error`` unless ``value`` is a finite int or float."""
    check(_is_finite_number(value), name, value, "must be a finite number", error)


def check_positive(name: str, value: float, error: type[Exception] = ConfigError) -> None:
    """Raise ``error`` unless ``value`` is a finite number > 0."""
    check_finite(name, value, error)
    check(value > 0, name, value, "must be > 0", error)


def check_nonnegative(name: str, value: float, error: type[Exception] = ConfigError) -> None:
    """Raise ``error`` unless ``value`` is a finite number >= 0."""
    check_finite(name, value, error)
    check(value >= 0, name, value, "must be >= 0", error)


def check_unit(name: str, value: float, error: type[Exception] = ConfigError) -> None:
    """Raise ``error`` unless ``value`` is a finite number in [0, 1]."""
    check_finite(name, value, error)
    check(0 <= value <= 1, name, value, "must be in [0, 1]", error)


# --------------------------------------------------------------------------- declarations


def _bound(value: float) -> str:
    """A range bound as written in messages: ``0``, ``1``, ``0.5``, ``-90``."""
    return str(int(value)) if float(value).is_integer() else repr(value)


@dataclass(frozen=True)
class Declaration:
    """One parameter's declaration: default, unit, allowed range, the paper's value.

    ``paper`` is the value the paper sets (Sec. VII) and ``eq`` where it uses it.
    ``as_paper`` is the value :meth:`Params.paper` sets: for an option beyond the paper,
    the value that gives the paper's behaviour; for a paper value that does not carry
    over to this implementation (``paper_note`` says why), the value used instead.
    """

    default: Any
    unit: str = ""
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    choices: tuple[Any, ...] | None = None
    nonempty: bool = False  #: a tuple that must have at least one element
    expect: str | None = None  #: the expectation of every failure, instead of the range's
    paper: Any = MISSING
    as_paper: Any = MISSING
    paper_note: str = ""
    eq: str = ""
    doc: str = ""
    see: str = ""  #: the decision record of an option beyond the paper

    @property
    def beyond_paper(self) -> bool:
        """Whether this is an option the paper does not have (only ``as_paper`` is given)."""
        return self.paper is MISSING and self.as_paper is not MISSING

    @property
    def paper_setting(self) -> Any:
        """The value :meth:`Params.paper` sets (``MISSING``: it keeps the default)."""
        return self.paper if self.as_paper is MISSING else self.as_paper

    @property
    def bounded(self) -> bool:
        return any(b is not None for b in (self.ge, self.gt, self.le, self.lt))

    def range_text(self) -> str:
        """The allowed range as ``"> 0"``, ``">= 1"``, ``"[0, 1]"`` or ``"(0, 1]"`` ('' if none)."""
        lo = (">=", self.ge) if self.ge is not None else (">", self.gt)
        hi = ("<=", self.le) if self.le is not None else ("<", self.lt)
        if lo[1] is not None and hi[1] is not None:
            left = "[" if lo[0] == ">=" else "("
            right = "]" if hi[0] == "<=" else ")"
            return f"{left}{_bound(lo[1])}, {_bound(hi[1])}{right}"
        for op, b in (lo, hi):
            if b is not None:
                return f"{op} {_bound(b)}"
        return ""

    def expectation(self) -> str:
        """The message's expectation when a value is out of range."""
        if self.expect is not None:
            return self.expect
        text = self.range_text()
        return f"must be in {text}" if text.startswith(("[", "(")) else f"must be {text}"

    def in_range(self, value: float) -> bool:
        """Whether the number ``value`` lies in the declared range."""
        return (
            (self.ge is None or value >= self.ge)
            and (self.gt is None or value > self.gt)
            and (self.le is None or value <= self.le)
            and (self.lt is None or value < self.lt)
        )


def param(
    default: Any,
    *,
    unit: str = "",
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: tuple[Any, ...] | None = None,
    nonempty: bool = False,
    expect: str | None = None,
    paper: Any = MISSING,
    as_paper: Any = MISSING,
    paper_note: str = "",
    eq: str = "",
    doc: str = "",
    see: str = "",
) -> Any:
    """A dataclass field with ``default`` and its :class:`Declaration` in the metadata.

    ``ge``/``gt``/``le``/``lt`` bound a number (or every element of a tuple); a
    ``Literal[...]`` annotation gives the choices unless ``choices`` is given. ``see``
    cites the decision record of an option beyond the paper,
    ``docs/decisions/NNNN-<option-name>.md``.
    """
    decl = Declaration(
        default=default,
        unit=unit,
        ge=ge,
        gt=gt,
        le=le,
        lt=lt,
        choices=choices,
        nonempty=nonempty,
        expect=expect,
        paper=paper,
        as_paper=as_paper,
        paper_note=paper_note,
        eq=eq,
        doc=doc,
        see=see,
    )
    return dataclasses.field(default=default, metadata={DECLARATION_KEY: decl})


def declaration(cls: type, name: str) -> Declaration:
    """The :class:`Declaration` of field ``name`` of the parameter dataclass ``cls``."""
    for f in dataclasses.fields(cls):
        if f.name == name and DECLARATION_KEY in f.metadata:
            return f.metadata[DECLARATION_KEY]
    raise KeyError(f"{cls.__name__} declares no parameter {name!r}")


@functools.cache
def _declared_fields(cls: type) -> tuple[tuple[str, Any, Declaration], ...]:
    """``(name, annotation, declaration)`` of each declared field of ``cls``, in order."""
    hints = typing.get_type_hints(cls)
    return tuple(
        (f.name, hints[f.name], f.metadata[DECLARATION_KEY])
        for f in dataclasses.fields(cls)
        if DECLARATION_KEY in f.metadata
    )


def type_name(tp: Any) -> str:
    """An annotation's name in the parameter table and messages: ``"float"``, ``"tuple"``, ...

    A ``tuple[...]`` is ``"tuple"`` and a ``Literal`` (of strings) ``"str"``; any other
    annotation is its ``__name__``.
    """
    origin = typing.get_origin(tp)
    if origin is tuple:
        return "tuple"
    if origin is Literal:
        return "str"
    return getattr(tp, "__name__", str(tp))


def choices_of(tp: Any, decl: Declaration) -> tuple[Any, ...] | None:
    """The allowed values of a field: ``decl.choices``, or the arguments of a ``Literal``."""
    if decl.choices is not None:
        return decl.choices
    if typing.get_origin(tp) is Literal:
        return typing.get_args(tp)
    return None


def _is_integer(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _check_field(name: str, value: Any, tp: Any, decl: Declaration, error: type[Exception]):
    """Check one field's value against its annotation's kind and its declaration."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None and len(args) < len(typing.get_args(tp)):
            return  # an optional field left unset
        tp = args[0] if len(args) == 1 else tp
    options = choices_of(tp, decl)
    if options is not None:
        listed = ", ".join(repr(a) for a in options)
        check(value in options, name, value, f"must be one of {listed}", error)
        return
    expectation = decl.expectation()
    if typing.get_origin(tp) is tuple:
        items = value if isinstance(value, tuple) else ()
        check(isinstance(value, tuple), name, value, decl.expect or "must be a tuple", error)
        if decl.nonempty:
            check(len(items) > 0, name, value, decl.expect or "must not be empty", error)
        if decl.bounded:
            ok = all(isinstance(v, numbers.Real) and decl.in_range(v) for v in items)
            check(ok, name, value, expectation, error)
        return
    if not decl.bounded:
        return
    if tp is int:
        check(_is_integer(value), name, value, decl.expect or "must be an integer", error)
    else:
        check(
            _is_finite_number(value), name, value, decl.expect or "must be a finite number", error
        )
    check(decl.in_range(value), name, value, expectation, error)


def validate(obj: Any, error: type[Exception] = ConfigError) -> None:
    """Check every declared field of the dataclass ``obj``; raise ``error`` at the first bad one."""
    for name, tp, decl in _declared_fields(type(obj)):
        _check_field(name, getattr(obj, name), tp, decl, error)


def declared_fields(cls: type) -> tuple[tuple[str, Any, Declaration], ...]:
    """``(name, annotation, declaration)`` of every declared field of ``cls``, in order."""
    return _declared_fields(cls)

"""All parameters (:class:`Params`), the paper's settings and the table of declarations."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .declare import MISSING, choices_of, declared_fields, type_name
from .mission import MissionParams
from .perception import (
    AppearanceParams,
    HelipadParams,
    MarkerParams,
    ObjectParams,
    SaliencyParams,
    TrackerParams,
)
from .search import SearchParams


@dataclass(frozen=True)
class Params:
    """All tunable parameters. ``--params FILE`` overrides any subset of them."""

    saliency: SaliencyParams = field(default_factory=SaliencyParams)
    appearance: AppearanceParams = field(default_factory=AppearanceParams)
    objects: ObjectParams = field(default_factory=ObjectParams)
    tracking: TrackerParams = field(default_factory=TrackerParams)
    helipad: HelipadParams = field(default_factory=HelipadParams)
    marker: MarkerParams = field(default_factory=MarkerParams)
    search: SearchParams = field(default_factory=SearchParams)
    mission: MissionParams = field(default_factory=MissionParams)

    @classmethod
    def paper(cls) -> Params:
        """The paper's settings: each declared paper value, and its behaviour for each option.

        Every field with a paper value (Sec. VII) takes it, and every option beyond the
        paper the value that gives the paper's behaviour (``as_paper`` of its declaration,
        which also stands in where the paper's literal value does not carry over: xi,
        tau_s, cell_m). Everything else keeps its default.
        """
        sections = {}
        for f in dataclasses.fields(cls):
            section = f.default_factory()  # type: ignore[misc]
            changes = {
                name: decl.paper_setting
                for name, _, decl in declared_fields(type(section))
                if decl.paper_setting is not MISSING
            }
            sections[f.name] = dataclasses.replace(section, **changes)
        return cls(**sections)


@dataclass(frozen=True)
class ParamRow:
    """One row of the parameter table: a declaration with its section and name."""

    section: str  #: the TOML table, e.g. ``"helipad"``
    name: str
    type: str  #: ``"float"``, ``"int"``, ``"bool"``, ``"str"``, ``"tuple"``
    default: Any
    unit: str
    range: str  #: ``"> 0"``, ``"[0, 1]"``, ``"one of 'a', 'b'"`` or ``""``
    paper: Any  #: the paper's value, ``None`` where the paper sets none
    as_paper: Any  #: the value :meth:`Params.paper` sets, ``None`` where it keeps the default
    beyond_paper: bool  #: an option the paper does not have
    paper_note: str
    eq: str  #: the paper's equation or section, e.g. ``"eq. 13-15"``
    doc: str
    see: str  #: the decision record of an option beyond the paper, ``""`` if none


def declarations() -> list[ParamRow]:
    """Every parameter's declaration, section by section in :class:`Params` order."""
    rows = []
    for f in dataclasses.fields(Params):
        section_cls = type(f.default_factory())  # type: ignore[misc]
        for name, tp, decl in declared_fields(section_cls):
            options = choices_of(tp, decl)
            if options is not None:
                range_text = "one of " + ", ".join(repr(a) for a in options)
            else:
                range_text = decl.range_text()
            setting = decl.paper_setting
            rows.append(
                ParamRow(
                    section=f.name,
                    name=name,
                    type=type_name(tp),
                    default=decl.default,
                    unit=decl.unit,
                    range=range_text,
                    paper=None if decl.paper is MISSING else decl.paper,
                    as_paper=None if setting is MISSING else setting,
                    beyond_paper=decl.beyond_paper,
                    paper_note=decl.paper_note,
                    eq=decl.eq,
                    doc=decl.doc,
                    see=decl.see,
                )
            )
    return rows

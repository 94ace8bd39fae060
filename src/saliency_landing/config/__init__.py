"""Parameters with the paper's defaults (Sec. VII), declared once, and validated TOML loading.

Every parameter group is a frozen dataclass whose fields are declared with
:func:`~.declare.param` (default, unit, range, the paper's value and equation); its
``__post_init__`` runs :func:`~.declare.validate`, which raises
:class:`~saliency_landing.errors.ConfigError` naming the field and value. :func:`from_mapping`
builds any such dataclass (nested ones included) from a plain mapping, checking unknown keys
and types and naming the full key path; the scenario loader uses the same function with
:class:`~saliency_landing.errors.ScenarioError`. :meth:`Params.paper` gives the paper's
settings and :func:`declarations` the table of every parameter.
"""

from __future__ import annotations

from .declare import (
    MISSING,
    Declaration,
    check,
    check_finite,
    check_nonnegative,
    check_positive,
    check_unit,
    declaration,
    param,
    validate,
)
from .mission import MissionParams
from .params import ParamRow, Params, declarations
from .perception import (
    AppearanceParams,
    FusionMode,
    HelipadParams,
    MarkerParams,
    ObjectParams,
    SaliencyParams,
    ScalingName,
    TrackerParams,
    WeightMaps,
)
from .search import PAPER_CELL_M, SearchParams, StrategyName
from .toml import (
    dump_params_toml,
    from_mapping,
    load_params,
    params_from_dict,
    read_toml,
    to_dict,
)

__all__ = [
    "MISSING",
    "PAPER_CELL_M",
    "AppearanceParams",
    "Declaration",
    "FusionMode",
    "HelipadParams",
    "MarkerParams",
    "MissionParams",
    "ObjectParams",
    "ParamRow",
    "Params",
    "SaliencyParams",
    "ScalingName",
    "SearchParams",
    "StrategyName",
    "TrackerParams",
    "WeightMaps",
    "check",
    "check_finite",
    "check_nonnegative",
    "check_positive",
    "check_unit",
    "declaration",
    "declarations",
    "dump_params_toml",
    "from_mapping",
    "load_params",
    "param",
    "params_from_dict",
    "read_toml",
    "to_dict",
    "validate",
]

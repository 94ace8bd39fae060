"""The project's error types. Each names the offending key path and value."""

from __future__ import annotations


class SaliencyLandingError(Exception):
    """Base class of the project's own errors."""


class ConfigError(SaliencyLandingError, ValueError):
    """A parameter file or parameter value is malformed (unknown key, wrong type, out of range)."""


class ScenarioError(SaliencyLandingError, ValueError):
    """A scenario file or scenario value is malformed; the message names the key path."""


class OutputError(SaliencyLandingError, OSError):
    """A result file cannot be written (disk full, no permission); what was written is kept."""


class MissingExtraError(SaliencyLandingError, ImportError):
    """An optional dependency is missing; the message names the extra that installs it."""


def require(module: str, extra: str):
    """Import ``module`` lazily, or raise ``MissingExtraError`` naming the extra to install."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise MissingExtraError(
            f"{module} is not installed: pip install 'saliency-landing[{extra}]'"
        ) from exc

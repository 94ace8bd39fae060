"""The package map's import rules: kept by the tree as it is, broken by each forbidden import.

The contracts live in ``pyproject.toml`` (``[tool.importlinter]``); CI runs ``lint-imports``.
Here each contract is broken on purpose, in a copy of the package, by one import it forbids,
and ``lint-imports`` must name that contract as broken.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "saliency_landing"

pytest.importorskip("importlinter")


def _contracts() -> list[dict]:
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["tool"]["importlinter"]["contracts"]


def _lint(src: Path, config: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(src)}
    code = (
        "import sys; from importlinter.cli import lint_imports_command; "
        "sys.exit(lint_imports_command())"
    )
    return subprocess.run(
        [sys.executable, "-c", code, "--config", str(config), "--no-cache"],
        capture_output=True,
        text=True,
        env=env,
        cwd=src,
        timeout=120,
    )


@pytest.fixture(scope="module")
def package_copy(tmp_path_factory) -> Path:
    src = tmp_path_factory.mktemp("src")
    shutil.copytree(PACKAGE, src / "saliency_landing", ignore=shutil.ignore_patterns("__pycache__"))
    return src


def _config_file(directory: Path) -> Path:
    path = directory / "importlinter.toml"
    shutil.copy(ROOT / "pyproject.toml", path)
    return path


def _broken(output: str) -> set[str]:
    return {name for name in (c["name"] for c in _contracts()) if f"{name} BROKEN" in output}


def test_the_tree_keeps_every_contract(package_copy):
    run = _lint(package_copy, _config_file(package_copy))
    assert run.returncode == 0, run.stdout + run.stderr
    assert f"Contracts: {len(_contracts())} kept, 0 broken." in run.stdout


# (module to edit, import to add, the contract it must break)
BREAKS = [
    (
        "perception/saliency.py",
        "from . import helipad as _h",
        "No import cycles between sibling modules, at any depth",
    ),
    ("geo.py", "from . import search as _s", "Imports flow down the package map"),
    (
        "search/utility.py",
        "from .. import runner as _r",
        "The pure core never imports a world, an adapter or the composition above it",
    ),
    (
        "perception/objects.py",
        "from ..interfaces import ports as _p",
        "The pure core never imports a world, an adapter or the composition above it",
    ),
    (
        "sim/world.py",
        "from ..mission import glint as _g",
        "The simulator and the mission logic meet only through the ports",
    ),
    (
        "mission/station.py",
        "from ..sim import world as _w",
        "The simulator and the mission logic meet only through the ports",
    ),
    (
        "interfaces/ports.py",
        "from ..perception import saliency as _s",
        "The ports import no world and no logic",
    ),
    (
        "interfaces/mavlink/frames.py",
        "from ...search import drift as _d",
        "Adapters serve the ports from the world and hold no logic",
    ),
]


@pytest.mark.parametrize(("module", "line", "contract"), BREAKS, ids=[b[0] for b in BREAKS])
def test_a_forbidden_import_breaks_its_contract(package_copy, module, line, contract):
    path = package_copy / "saliency_landing" / module
    original = path.read_text()
    try:
        path.write_text(original + f"\n{line}  # noqa\n")
        run = _lint(package_copy, _config_file(package_copy))
    finally:
        path.write_text(original)
    assert run.returncode != 0
    assert contract in _broken(run.stdout), run.stdout

"""Packaging: every package is installed under truckgym, assets resolve, the CLI is wired."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import truckgym
import truckgym.envs
from truckgym import cli
from truckgym.assets import asset, load_toml

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_in_the_tree_is_listed_in_pyproject():
    listed = set(
        tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {"truckgym"}
    for init in ROOT.rglob("__init__.py"):
        rel = init.parent.relative_to(ROOT)
        skipped = rel.parts and rel.parts[0] in {"tests", "build", "docs"}
        if skipped or any(p.startswith(".") for p in rel.parts):
            continue
        if rel.parts:
            found.add("truckgym." + ".".join(rel.parts))
    assert found == listed


def test_no_generic_top_level_modules_are_importable_from_the_install():
    # `envs`, `eval`, `agents` must only exist as truckgym.envs etc.
    for name in ("envs", "agents"):
        proc = subprocess.run(
            [sys.executable, "-c", f"import {name}"], cwd="/", capture_output=True, text=True
        )
        assert proc.returncode != 0, f"a top-level module {name!r} is installed"
    assert truckgym.envs.__name__ == "truckgym.envs"


def test_assets_resolve_through_importlib_resources():
    doc = load_toml("tires/truck_315_80R22.5_lugre.toml")
    assert "params" in doc
    with pytest.raises(FileNotFoundError, match=re.escape("no asset 'tires/no_such_file.toml'")):
        asset("tires/no_such_file.toml")


def test_cli_lists_every_command_and_each_module_has_run():
    parser = cli.build_parser()
    help_text = parser.format_help()
    for name, (module_name, _) in cli.COMMANDS.items():
        assert name in help_text
        module = __import__(module_name, fromlist=["run"])
        assert callable(module.run) and callable(module.add_arguments)


def test_console_script_runs():
    proc = subprocess.run(
        [sys.executable, "-m", "truckgym.cli", "--version"], capture_output=True, text=True
    )
    assert proc.returncode == 0 and "truckgym" in proc.stdout

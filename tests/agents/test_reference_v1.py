"""The shipped LongDownhill-v1 reference policies (``ppo_v1``): their files, every seed's model
and logs, the recorded commands, loading and deterministic actions."""

from __future__ import annotations

import csv
import tomllib
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

import truckgym  # noqa: F401
from truckgym.agents.benchmark import expand_runs
from truckgym.agents.policy import REFERENCES, reference_model_path, reference_seed_paths

from .conftest import assert_loads_and_acts_deterministically

ROOT = Path(__file__).resolve().parents[2]
#: the shipped -v1 references (SAC joins when its three seeds have finished)
NAMES = ("ppo_v1",)
FILES = ("model.zip", "vecnormalize.pkl", "config.yaml", "learning_curves.png", "seeds.csv")
VEHICLES = ["rigid_6x4_exhaust", "rigid_6x4_retarder", "tractor_semitrailer_6axle"]


def _shipped_by_pyproject() -> set[Path]:
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]["truckgym.assets"]
    return {p for pat in patterns for p in (ROOT / "assets").glob(pat)}


@pytest.mark.parametrize("name", NAMES)
def test_the_reference_and_every_seed_are_shipped(name):
    """The shipped model is one of at least three seeds, byte for byte, each seed with its model,
    config and logs, and pyproject's package data takes all of them."""
    base = reference_model_path(name).parent
    shipped = _shipped_by_pyproject()
    for f in FILES:
        assert (base / f).is_file(), f
        assert ROOT / "assets" / REFERENCES[name] / f in shipped, f
    seeds = reference_seed_paths(name)
    assert len(seeds) >= 3
    for m in seeds:
        for f in ("model.zip", "vecnormalize.pkl", "config.yaml", "progress.csv"):
            assert (m.parent / f).is_file() and ROOT / "assets" / m.parent.relative_to(
                ROOT / "assets"
            ) / f in shipped, (m.parent, f)
    model = reference_model_path(name).read_bytes()
    assert sum(m.read_bytes() == model for m in seeds) == 1
    with (base / "seeds.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(seeds)
    assert [r["shipped"] for r in rows].count("yes") == 1
    for r in rows:
        assert int(r["agent_steps"]) > 0 and float(r["wall_time_s"]) > 0
        assert int(r["env_steps"]) == 10 * int(r["agent_steps"])  # ActionRepeat 10


@pytest.mark.parametrize("name", NAMES)
def test_the_commands_and_the_training_distribution_are_recorded(name):
    base = reference_model_path(name).parent
    text = (base / "config.yaml").read_text()
    cfg = yaml.safe_load(text)
    assert cfg["algo"] == name.split("_")[0] and cfg["env"] == "truckgym/LongDownhill-v1"
    kw = cfg["env_kwargs"]
    assert kw["vehicle_choices"] == VEHICLES  # one policy for the three vehicles
    assert kw["action_mode"] == "descent" and kw["observation"] == "descent"
    assert kw["payload_range"] == [0.5, 1.3] and kw["slope_range"] == [0.03, 0.1]
    assert cfg["registered_kwargs"]["reward_weights"] == {"brake_limit": 50.0, "brake": 20.0}
    header = [ln for ln in text.splitlines() if ln.startswith("#")]
    assert any("truckgym train" in ln for ln in header)
    assert any("truckgym publish-reference" in ln for ln in header)


@pytest.mark.parametrize("name", NAMES)
def test_the_reference_loads_and_acts_deterministically(name):
    env = gym.make("truckgym/LongDownhill-v1", vehicle="tractor_semitrailer_6axle", slope=0.08)
    assert_loads_and_acts_deterministically(name, env, "descent")


def test_the_seeds_of_a_reference_are_runs_of_the_benchmark():
    runs = expand_runs("ppo_v1:seeds")
    assert runs == [f"sb3:{p}" for p in reference_seed_paths("ppo_v1")] and len(runs) >= 3

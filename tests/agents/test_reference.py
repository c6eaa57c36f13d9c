"""The shipped reference PPO policy: its files, its config, loading, deterministic actions."""

from __future__ import annotations

import tomllib
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

import truckgym  # noqa: F401
from truckgym.agents.controllers import REFERENCE_DIR, reference_model_path
from truckgym.assets import asset

from .conftest import assert_loads_and_acts_deterministically

ROOT = Path(__file__).resolve().parents[2]
FILES = ("model.zip", "vecnormalize.pkl", "config.yaml", "learning_curve.png")


def test_the_reference_files_are_shipped():
    for name in FILES:
        assert asset(f"{REFERENCE_DIR}/{name}").is_file(), name
    assert reference_model_path().stat().st_size < 1_000_000  # a small zip
    # and pyproject ships them (package data is only what the patterns name)
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]["truckgym.assets"]
    shipped = {p for pat in patterns for p in (ROOT / "assets").glob(pat)}
    for name in FILES:
        assert ROOT / "assets" / REFERENCE_DIR / name in shipped, name


def test_the_training_config_is_recorded():
    cfg = yaml.safe_load(asset(f"{REFERENCE_DIR}/config.yaml").read_text())
    assert cfg["algo"] == "ppo" and cfg["env"] == "truckgym/LongDownhill-v0"
    assert isinstance(cfg["seed"], int)
    kw = cfg["env_kwargs"]
    assert kw["slope_range"] == [0.02, 0.1] and kw["roughness_classes"] == ["A", "B", "C"]
    assert kw["action_mode"] == "target_speed"
    assert cfg["result"]["timesteps"] >= cfg["timesteps"] > 0  # whole rollouts
    assert cfg["result"]["wall_time_s"] > 0 and cfg["result"]["steps_per_s"] > 0


def test_the_reference_loads_and_acts_deterministically():
    env = gym.make(
        "truckgym/LongDownhill-v0", action_mode="target_speed", slope=0.08, roughness_class="C"
    )
    assert_loads_and_acts_deterministically("ppo", env, "target_speed")


@pytest.mark.slow
def test_the_reference_reads_the_road_and_beats_every_constant_cruise():
    """Three LongDownhill episodes of the standard suite (6 % descent, dry; classes A, B, C):
    the policy completes each, drives faster the smoother the road, and its total return is
    higher than that of any constant cruise that brackets the best constant speed of the suite
    (40-60 km/h; benchmark table in docs/agents.md). No speed is good on all three roads under
    the reward's time term (docs/envs.md "Rewards"), so this cannot pass by driving one."""
    from truckgym.agents.benchmark import load_suite, run_episode

    picked = [
        s
        for s in load_suite("standard")
        if s.kwargs.get("slope") == 0.06 and s.kwargs["adhesion"] == "dry_asphalt"
    ]
    assert [s.kwargs["roughness_class"] for s in picked] == ["A", "B", "C"]
    ppo = [run_episode("ppo", sc) for sc in picked]
    assert [r["end"] for r in ppo] == ["end"] * 3
    speeds = [r["mean_speed_kmh"] for r in ppo]
    assert speeds[0] > speeds[1] > speeds[2], speeds
    total = sum(r["return"] for r in ppo)
    for v in (40, 50, 60):
        cruise = sum(run_episode(f"cruise:{v}", sc)["return"] for sc in picked)
        assert total > cruise, (v, total, cruise)

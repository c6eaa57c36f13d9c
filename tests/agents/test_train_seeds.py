"""``truckgym train --seeds``: several seeds through the evaluator's backend, the per-seed table,
resume, and bad input naming the argument."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from stable_baselines3 import PPO

from truckgym import cli
from truckgym.agents import train
from truckgym.agents.train_seeds import SEED_COLUMNS, check_seeds

from .conftest import TINY


def _params(path):
    model = PPO.load(path, device="cpu")
    return np.concatenate([p.detach().numpy().ravel() for p in model.policy.parameters()])


@pytest.fixture(scope="module")
def two_seeds(tmp_path_factory):
    out = tmp_path_factory.mktemp("seeds")
    return train.run(out=str(out), seeds=[3, 4], jobs=1, **TINY), out


def test_every_seed_trains_into_its_own_directory_and_the_table_has_a_row_each(two_seeds):
    res, out = two_seeds
    assert [r["seed"] for r in res["seeds"]] == [3, 4]
    for seed in (3, 4):
        assert (out / f"seed_{seed}" / "model.zip").is_file()
    with open(res["csv"], newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == tuple(c for c, _, _ in SEED_COLUMNS)
    assert [int(r["seed"]) for r in rows] == [3, 4]
    for r in rows:
        assert int(r["timesteps"]) == 128 and int(r["env_steps"]) == 128  # action_repeat 1
        assert float(r["env_steps_per_s"]) > 0 and np.isfinite(float(r["best_eval_mean_return"]))
        assert float(r["best_eval_mean_return"]) >= float(r["last_eval_mean_return"])
    text = res["markdown"].read_text()
    assert "| seed |" in text and "| 3 |" in text
    # different seeds learn different weights
    a, b = (_params(out / f"seed_{k}" / "model.zip") for k in (3, 4))
    assert not np.array_equal(a, b)


def test_resume_continues_every_seed_from_its_checkpoint(two_seeds, tmp_path):
    _, out = two_seeds
    res = train.run(out=str(out), seeds=[3, 4], jobs=1, resume=True, **{**TINY, "timesteps": 256})
    assert [r["timesteps"] for r in res["seeds"]] == [256, 256]  # whole rollouts of 2 x 64
    # a seed without a checkpoint starts afresh instead of failing
    fresh = train.run(out=str(tmp_path), seeds=[5], jobs=1, resume=True, **TINY)
    assert fresh["seeds"][0]["timesteps"] == 128


@pytest.mark.slow
def test_a_seed_in_a_worker_process_learns_what_it_learns_here(two_seeds, tmp_path):
    """Two local worker processes (forkserver), seed 3 again: the same weights bit for bit."""
    _, out = two_seeds
    res = train.run(out=str(tmp_path), seeds=[3, 6], jobs=2, **TINY)
    assert [r["seed"] for r in res["seeds"]] == [3, 6]
    here = _params(out / "seed_3" / "checkpoints" / "model_128_steps.zip")
    there = _params(tmp_path / "seed_3" / "checkpoints" / "model_128_steps.zip")
    assert np.array_equal(here, there)


def test_the_cli_takes_seeds_and_the_backend():
    parser = cli.build_parser()
    args = parser.parse_args(["train", "--seeds", "0", "1", "2", "--jobs", "2"])
    assert args.seeds == [0, 1, 2] and args.jobs == 2 and args.backend == "local"


@pytest.mark.parametrize("seeds", [[], [1, 1], [-1], [1.5], [True], "0", None.__class__])
def test_bad_seeds_name_the_argument(seeds):
    with pytest.raises(ValueError, match="seeds must"):
        check_seeds(seeds)


def test_the_backend_without_seeds_is_refused(tmp_path):
    with pytest.raises(ValueError, match="jobs, backend and address go with seeds"):
        train.run(out=str(tmp_path), jobs=2, **TINY)

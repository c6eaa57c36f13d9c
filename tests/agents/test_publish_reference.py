"""``truckgym publish-reference``: the training cost read from the logs (resumed parts too), the
seed chosen on the validation suite, and everything a reference directory must hold."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest
import yaml

from truckgym.agents import reference, train

from .conftest import TINY

SUITE = {  # two short v0 scenarios: the choice needs episodes, not long ones
    "seed": 900,
    "groups": [
        {
            "env": "truckgym/LongDownhill-v0",
            "kwargs": {"max_episode_steps": 30},
            "grid": {"slope": [0.04, 0.08]},
        }
    ],
}


@pytest.fixture(scope="module")
def seeds(tiny_run, tmp_path_factory):
    """Two finished seeds: seed 0 the shared tiny run resumed once (a stopped part), seed 1 in
    one part."""
    _, first = tiny_run
    root = tmp_path_factory.mktemp("seeds")
    s0 = root / "seed_0"
    shutil.copytree(first, s0)
    train.run(out=str(s0), resume=True, **{**TINY, "timesteps": 256})
    s1 = root / "seed_1"
    train.run(out=str(s1), seed=1, **{**TINY, "timesteps": 256})
    return root, [s0, s1]


def test_the_cost_counts_every_part(seeds):
    _, (s0, s1) = seeds
    parts = reference.training_parts(s0)
    # the first part ran to 128 and was resumed from its last checkpoint, at 128: nothing lost
    assert [(p.start, p.end) for p in parts] == [(0, 128), (128, 256)]
    # SB3 logs whole seconds, so a tiny part on a fast machine may log 0: no wall-time bound
    assert all(p.wall_s >= 0 for p in parts)
    cost = reference.seed_cost(s0)
    assert cost["agent_steps"] == 256 and cost["env_steps"] == 256  # action_repeat 1
    assert cost["discarded_agent_steps"] == 0 and cost["parts"] == 2
    assert cost["wall_time_s"] == pytest.approx(sum(p.wall_s for p in parts))
    assert cost["episodes"] == 4  # per part, 64 steps in each of 2 envs: one 40-step episode
    one = reference.seed_cost(s1)
    assert one["parts"] == 1 and one["agent_steps"] == 256


def test_a_part_stopped_after_its_checkpoint_is_counted_as_discarded(seeds, tmp_path):
    _, (s0, _) = seeds
    run = tmp_path / "run"
    shutil.copytree(s0, run)
    # as if the first part had gone on to 200 steps before it was stopped and resumed at 128
    path = run / "progress_until_128.csv"
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    rows[-1]["time/total_timesteps"] = "200"
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    cost = reference.seed_cost(run)
    assert cost["discarded_agent_steps"] == 200 - 128 and cost["agent_steps"] == 256


def test_the_last_and_best_evaluations_span_every_part(seeds, tmp_path):
    """A last part too short for an evaluation keeps the earlier part's last one (not NaN), and
    the best is over all parts, in training order."""
    _, (s0, _) = seeds
    run = tmp_path / "run"
    shutil.copytree(s0, run)
    ev = run / "eval"
    for p in ev.glob("evaluations*.npz"):
        p.unlink()
    np.savez(ev / "evaluations_until_64.npz", timesteps=[32, 64], results=[[5.0, 7.0], [1.0, 1.0]])
    np.savez(ev / "evaluations_until_200.npz", timesteps=[160], results=[[-3.0, -1.0]])
    np.savez(ev / "evaluations.npz", timesteps=np.zeros(0), results=np.zeros((0, 2)))
    cost = reference.seed_cost(run)
    assert cost["last_eval_return"] == -2.0  # the 200-part's, after the 64-part's by number
    assert cost["best_eval_return"] == 6.0


def test_the_commands_repeat_what_differs_from_the_packaged_file(seeds):
    """A command given the recorded options trains what the run trained: every option and
    override that is not the packaged file's is in it, and parsing it back gives the run's
    configuration."""
    import shlex

    from truckgym.agents.config import TrainConfig, resolve_config
    from truckgym.cli import build_parser

    _, (_, s1) = seeds
    cfg = TrainConfig.load(s1 / "config.yaml")
    (command,) = reference.train_commands(s1, cfg)
    for flag in ("--timesteps 256", "--checkpoint-freq 64", "--vec-env dummy", "--eval-freq 128"):
        assert flag in command
    assert "--n-envs" not in command  # the packaged PPO file's 2
    args = build_parser().parse_args(shlex.split(command)[1:])
    again = resolve_config(
        args.algo,
        args.env,
        seed=args.seed,
        timesteps=args.timesteps,
        n_envs=args.n_envs,
        hyperparams=args.hyperparams,
        env_kwargs=args.env_kwargs,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        checkpoint_freq=args.checkpoint_freq,
        vec_env=args.vec_env,
        action_repeat=args.action_repeat,
    )
    for name in (
        "timesteps",
        "n_envs",
        "hyperparams",
        "env_kwargs",
        "eval_freq",
        "eval_episodes",
        "checkpoint_freq",
        "vec_env",
        "action_repeat",
    ):
        assert getattr(again, name) == getattr(cfg, name), name


def test_publish_ships_the_best_on_validation_seed_with_every_seeds_logs(seeds, tmp_path):
    _, dirs = seeds
    suite = tmp_path / "validation.yaml"
    suite.write_text(yaml.safe_dump(SUITE))
    out = tmp_path / "ref"
    res = reference.run(
        runs=[str(d) for d in dirs], out=str(out), suite=str(suite), jobs=1, progress=False
    )
    rows = res["rows"]
    assert [r["seed"] for r in rows] == [0, 1]
    iqm = [r["validation_iqm"] for r in rows]
    assert all(np.isfinite(iqm))
    best = int(np.argmax(iqm)) if iqm[0] != iqm[1] else 0
    assert res["best_seed"] == best
    assert [r["shipped"] for r in rows] == ["yes" if k == best else "" for k in range(2)]
    # the shipped model is the chosen seed's, byte for byte
    assert (out / "model.zip").read_bytes() == (dirs[best] / "model.zip").read_bytes()
    for k in (0, 1):
        seed_dir = out / "seeds" / f"seed_{k}"
        for name in (
            "model.zip",
            "vecnormalize.pkl",
            "config.yaml",
            "progress.csv",
            "monitor/0.monitor.csv",
            "eval/evaluations.npz",
        ):
            assert (seed_dir / name).is_file(), (k, name)
    assert (out / "seeds" / "seed_0" / "progress_until_128.csv").is_file()
    assert (out / "learning_curves.png").stat().st_size > 0
    assert (out / "validation" / "summary.md").is_file()
    head = (out / "config.yaml").read_text().splitlines()
    commands = [line for line in head if line.startswith("#   truckgym")]
    assert sum("--resume" in c for c in commands) == 1  # seed 0's second part
    assert commands[-1].startswith("#   truckgym publish-reference")
    assert yaml.safe_load((out / "config.yaml").read_text())["seed"] == best
    with (out / "seeds.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert [int(r["seed"]) for r in table] == [0, 1]
    readme = (out / "README.md").read_text()
    assert "| seed |" in readme and "truckgym publish-reference" in readme
    # publishing again into the same directory reuses the logged validation episodes
    again = reference.run(
        runs=[str(d) for d in dirs], out=str(out), suite=str(suite), jobs=1, progress=False
    )
    assert [r["validation_iqm"] for r in again["rows"]] == iqm
    summary = (out / "validation" / "summary.md").read_text()
    assert "4 taken from the resumed log" in summary  # 2 seeds x 2 scenarios


def test_bad_runs_are_named(seeds, tmp_path):
    _, (s0, s1) = seeds
    with pytest.raises(ValueError, match="does not exist"):
        reference.run(runs=[str(tmp_path)], out=str(tmp_path / "o"))
    other = tmp_path / "other"
    shutil.copytree(s1, other)
    cfg = yaml.safe_load((other / "config.yaml").read_text())
    cfg["hyperparams"]["n_epochs"] = 2
    (other / "config.yaml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(ValueError, match="differ in hyperparams"):
        reference.run(runs=[str(s0), str(other)], out=str(tmp_path / "o"))
    with pytest.raises(ValueError, match=r"seeds .* repeat"):
        reference.run(runs=[str(s1), str(s1)], out=str(tmp_path / "o"))


def test_the_shipped_references_are_controllers_and_their_seeds_runs(seeds, monkeypatch, tmp_path):
    from truckgym.agents import benchmark, policy
    from truckgym.agents.controllers import make_controller

    with pytest.raises(ValueError, match="unknown reference policy 'x'"):
        policy.reference_model_path("x")
    _, (s0, s1) = seeds
    ref = tmp_path / "ref"
    for k, d in enumerate((s0, s1)):
        shutil.copytree(d, ref / "seeds" / f"seed_{k}")
    real = policy._reference_dir
    monkeypatch.setattr(
        policy, "_reference_dir", lambda name: ref if name == "ppo_v1" else real(name)
    )
    with pytest.raises(ValueError, match="'ppo_v1' is not installed: no"):
        make_controller("ppo_v1")  # no model.zip at the top yet
    shutil.copy2(s1 / "model.zip", ref / "model.zip")
    assert make_controller("ppo_v1").name == "ppo_v1"
    runs = benchmark.expand_runs("ppo_v1:seeds")
    assert runs == [f"sb3:{ref / 'seeds' / f'seed_{k}' / 'model.zip'}" for k in (0, 1)]
    with pytest.raises(ValueError, match="takes no path"):
        make_controller("ppo_v1:seeds")

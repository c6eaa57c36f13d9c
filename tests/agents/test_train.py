"""``truckgym train`` end to end in a short mode: outputs, save/load, resume, bad input."""

from __future__ import annotations

import csv

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3 import PPO

import truckgym  # noqa: F401
from truckgym import cli
from truckgym.agents import train
from truckgym.agents.controllers import PolicyController, make_controller

from .conftest import TINY


def test_a_tiny_run_writes_everything(tiny_run):
    summary, out = tiny_run
    for name in (
        "model.zip",
        "vecnormalize.pkl",
        "config.yaml",
        "progress.csv",
        "learning_curve.png",
        "eval/evaluations.npz",
        "monitor/0.monitor.csv",
        "checkpoints/model_128_steps.zip",
        "checkpoints/vecnormalize_64_steps.pkl",
    ):
        assert (out / name).is_file(), name
    assert list(out.glob("events.out.tfevents.*")), "no TensorBoard events"
    assert summary["timesteps"] == 128 and summary["steps_per_s"] > 0
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["algo"] == "ppo" and cfg["seed"] == 0
    assert cfg["env_kwargs"]["max_episode_steps"] == 40
    assert cfg["result"]["timesteps"] == 128 and "stable_baselines3" in cfg["versions"]
    with (out / "progress.csv").open() as fh:
        cols = next(csv.reader(fh))
    # the comfort and safety metrics of info["metrics"] are logged (TensorBoard and CSV)
    for col in (
        "episode/a_v",
        "episode/max_ltr",
        "episode/max_brake_temperature",
        "episode/completed",
        "reward_terms/comfort",
        "eval/a_v",
        "eval/mean_reward",
    ):
        assert col in cols, col


def test_tensorboard_events_hold_the_metrics(tiny_run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    _, out = tiny_run
    acc = EventAccumulator(str(out))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"episode/a_v", "episode/max_ltr", "episode/a_w_z"} <= tags


def test_identical_deterministic_actions_after_reload(tiny_run):
    _, out = tiny_run
    env = gym.make("truckgym/LongDownhill-v0", action_mode="target_speed")
    try:
        obs, info = env.reset(seed=5)
        first = PolicyController.load(out / "model.zip")
        second = PolicyController.load(out / "model.zip")
        assert first.action_mode == "target_speed" and first.vecnormalize is not None
        first.check_spaces(env.observation_space, env.action_space)
        for _ in range(5):
            a, b = first.act(obs, info), second.act(obs, info)
            assert np.array_equal(a, b) and env.action_space.contains(a)
            # the same as SB3's own predict on the VecNormalize-d observation
            raw = PPO.load(out / "model.zip", device="cpu")
            ref, _ = raw.predict(first.vecnormalize.normalize_obs(obs), deterministic=True)
            assert np.array_equal(a, np.clip(ref, -1, 1).astype(np.float32))
            obs, *_, info = env.step(a)
    finally:
        env.close()
    assert make_controller(f"sb3:{out / 'model.zip'}").action_mode == "target_speed"


def test_resume_continues_from_the_newest_checkpoint(tiny_run, tmp_path):
    _, out = tiny_run
    import shutil

    run = tmp_path / "run"
    shutil.copytree(out, run)
    summary = train.run(out=str(run), resume=True, **{**TINY, "timesteps": 256})
    assert summary["timesteps"] == 256
    model = PPO.load(run / "model.zip", device="cpu")
    assert model.num_timesteps == 256
    # the first part's logs are kept beside the new ones, and the curve shows both
    assert (run / "progress_until_128.csv").is_file() and (run / "monitor_until_128").is_dir()
    assert (run / "eval" / "evaluations_until_128.npz").is_file()
    from truckgym.agents.plots import read_monitor

    steps, _ = read_monitor(run / "monitor")
    assert len(steps) == 4 and steps[-1] == 160  # one 40-step episode per env and part
    with pytest.raises(ValueError, match="resume: env_kwargs"):
        train.run(
            out=str(run),
            resume=True,
            **{**TINY, "timesteps": 300, "env_kwargs": ["max_episode_steps=41"]},
        )
    with pytest.raises(ValueError, match="resume: no checkpoint in"):
        train.run(out=str(tmp_path / "empty"), resume=True, **TINY)
    # the env id's registered defaults are recorded, and a change of them refuses the resume
    doc = yaml.safe_load((run / "config.yaml").read_text())
    assert doc["registered_kwargs"] == dict(gym.spec(doc["env"]).kwargs)
    doc["registered_kwargs"] = {"vehicle": "rigid_6x4_retarder"}
    (run / "config.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(ValueError, match="now registers the defaults"):
        train.run(out=str(run), resume=True, **{**TINY, "timesteps": 300})


def test_bad_input_is_named(tmp_path):
    with pytest.raises(ValueError, match="unknown algo 'a2c'"):
        train.run(algo="a2c", out=str(tmp_path))
    with pytest.raises(ValueError, match=r"config file .*missing\.yaml' does not exist"):
        train.run(config=str(tmp_path / "missing.yaml"), out=str(tmp_path))
    with pytest.raises(ValueError, match="unknown argument"):
        train.run(out=str(tmp_path), **{**TINY, "env_kwargs": ["wings=2"]})


def test_a_model_for_another_observation_space_is_refused(tmp_path):
    model = PPO("MlpPolicy", "Pendulum-v1", n_steps=16, batch_size=16, device="cpu")
    path = tmp_path / "pendulum.zip"
    model.save(path)
    ctrl = PolicyController.load(path)
    env = gym.make("truckgym/LongDownhill-v0", action_mode="target_speed")
    try:
        with pytest.raises(
            ValueError,
            match=r"pendulum\.zip.*observation space "
            r"Box\(shape=\(3,\)\).*observation space "
            r"Box\(shape=\(36,\)\)",
        ):
            ctrl.check_spaces(env.observation_space, env.action_space)
        obs, info = env.reset(seed=0)
        with pytest.raises(ValueError, match=r"expects observation space shape \(3,\)"):
            ctrl.act(obs, info)
    finally:
        env.close()
    with pytest.raises(ValueError, match=r"model file .*nothing\.zip' does not exist"):
        PolicyController.load(tmp_path / "nothing.zip")
    (tmp_path / "junk.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=r"junk\.zip' is not a loadable SB3 model"):
        PolicyController.load(tmp_path / "junk.zip")


def test_the_cli_parses_into_run(tmp_path, monkeypatch):
    seen = {}
    monkeypatch.setattr(train, "run", lambda **kw: seen.update(kw))
    cli.main(
        [
            "train",
            "--algo",
            "sac",
            "--timesteps",
            "10",
            "--n-envs",
            "1",
            "--out",
            str(tmp_path),
            "--env-kwargs",
            "slope=0.08",
            "--hyperparams",
            "gamma=0.9",
            "--resume",
            "--no-progress",
        ]
    )
    assert seen["algo"] == "sac" and seen["timesteps"] == 10 and seen["n_envs"] == 1
    assert seen["env_kwargs"] == ["slope=0.08"] and seen["hyperparams"] == ["gamma=0.9"]
    assert seen["resume"] is True and seen["progress"] is False


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_off_policy_algorithms_run(algo, tmp_path):
    summary = train.run(
        algo=algo,
        out=str(tmp_path),
        timesteps=64,
        n_envs=1,
        hyperparams=["learning_starts=32", "buffer_size=1000", "batch_size=16"],
        env_kwargs=["max_episode_steps=30"],
        eval_freq=0,
        checkpoint_freq=32,
        progress=False,
    )
    assert summary["timesteps"] == 64
    assert (tmp_path / "checkpoints" / "replay_buffer.pkl").is_file()
    ctrl = PolicyController.load(tmp_path / "model.zip")
    assert ctrl.action_mode == "target_speed"


@pytest.mark.slow
def test_subprocess_workers_train(tmp_path):
    summary = train.run(out=str(tmp_path), **{**TINY, "vec_env": "subproc", "eval_freq": 0})
    assert summary["timesteps"] == 128 and summary["episodes"] >= 2


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"vehicle": "no_such_truck"}, "vehicle"),
        ({"vehicle": "missing.toml"}, "vehicle"),
        ({"payload": 1.6}, "payload"),
        ({"payload": "heavy"}, "payload"),
        ({"vehicle": "rigid_6x4_retarder", "payload": -1.0}, "payload"),
    ],
)
def test_a_bad_vehicle_fails_before_training(tmp_path, kwargs, name):
    # an unknown algo would fail next: the vehicle is checked first
    with pytest.raises(ValueError, match=name):
        train.run(algo="a2c", out=str(tmp_path / "out"), **kwargs)
    assert not (tmp_path / "out").exists()


def test_vehicle_and_payload_land_in_the_config(tmp_path):
    train.run(
        out=str(tmp_path),
        **{
            **TINY,
            "timesteps": 64,
            "n_envs": 1,
            "eval_freq": 0,
            "checkpoint_freq": 0,
            "env_kwargs": ["max_episode_steps=20", "payload_range=[0.2, 1.0]"],
        },
        vehicle="rigid_6x4_exhaust",
        payload=0.5,
    )
    cfg = yaml.safe_load((tmp_path / "config.yaml").read_text())
    ekw = cfg["env_kwargs"]
    assert ekw["vehicle"] == "rigid_6x4_exhaust" and ekw["payload"] == 0.5
    assert "payload_range" not in ekw and ekw["max_episode_steps"] == 20  # --payload wins


def test_a_resume_keeps_the_best_evaluation_of_the_earlier_parts(tmp_path):
    """SB3 starts the best return from -inf, so without this the first evaluation after a
    resume would replace eval/best_model.zip whatever its return. At the resume the earlier
    parts' evaluations are the ``evaluations_until_*`` files (this part's is renamed)."""
    from truckgym.agents.train_seeds import best_eval_return

    ev = tmp_path / "eval"
    ev.mkdir()
    assert np.isnan(best_eval_return(tmp_path))  # none: the resume keeps SB3's -inf
    np.savez(ev / "evaluations_until_50.npz", timesteps=[25, 50], results=[[1.0, 3.0], [9.0, 7.0]])
    np.savez(ev / "evaluations_until_75.npz", timesteps=[75], results=[[4.0, 4.0]])
    assert best_eval_return(tmp_path) == 8.0


def test_the_resumed_callback_starts_from_the_best_earlier_evaluation(tiny_run, tmp_path):
    import shutil

    from stable_baselines3.common.callbacks import EvalCallback

    _, out = tiny_run
    run = tmp_path / "run"
    shutil.copytree(out, run)
    seen = []
    orig = EvalCallback._on_step

    def spy(self):
        seen.append(self.best_mean_reward)
        return orig(self)

    EvalCallback._on_step = spy
    try:
        train.run(out=str(run), resume=True, **{**TINY, "timesteps": 256})
    finally:
        EvalCallback._on_step = orig
    with np.load(run / "eval" / "evaluations_until_128.npz") as d:
        earlier = float(d["results"].mean(axis=1).max())
    assert seen and seen[0] == earlier

"""The one policy loader: where a model's statistics are found, which algorithms load."""

from __future__ import annotations

import pytest

from truckgym.agents.policy import LOADABLE_ALGOS, PolicyController, vecnormalize_path


def test_the_vecnormalize_statistics_that_go_with_a_model(tmp_path):
    model = tmp_path / "model.zip"
    assert vecnormalize_path(model) is None
    (tmp_path / "vecnormalize.pkl").write_bytes(b"")
    assert vecnormalize_path(model) == tmp_path / "vecnormalize.pkl"
    ckpt = tmp_path / "model_100_steps.zip"  # a checkpoint: only its own statistics
    assert vecnormalize_path(ckpt) is None
    (tmp_path / "vecnormalize_100_steps.pkl").write_bytes(b"")
    assert vecnormalize_path(ckpt) == tmp_path / "vecnormalize_100_steps.pkl"
    zoo = tmp_path / "zoo" / "LongDownhill.zip"  # RL Zoo: <env>.zip and <env>/vecnormalize.pkl
    (tmp_path / "zoo" / "LongDownhill").mkdir(parents=True)
    (tmp_path / "zoo" / "LongDownhill" / "vecnormalize.pkl").write_bytes(b"")
    assert vecnormalize_path(zoo) == tmp_path / "zoo" / "LongDownhill" / "vecnormalize.pkl"


def test_one_loader_names_an_unknown_algorithm(tmp_path):
    (tmp_path / "model.zip").write_bytes(b"stand-in")
    with pytest.raises(ValueError, match="algo must be one of"):
        PolicyController.load(tmp_path / "model.zip", algo="dqn")


def test_the_loadable_algorithms_are_those_of_sb3():
    import stable_baselines3 as sb3

    assert all(hasattr(sb3, a.upper()) for a in LOADABLE_ALGOS)
    assert {"ppo", "sac", "td3"} <= set(LOADABLE_ALGOS)  # what truckgym train makes


def test_a_missing_model_file_is_named(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        PolicyController.load(tmp_path / "none.zip")
    (tmp_path / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="is not a loadable SB3 model"):
        PolicyController.load(tmp_path / "model.zip", algo="ppo")
    with pytest.raises(ValueError, match="vecnormalize file"):
        PolicyController.load(tmp_path / "model.zip", vecnormalize=tmp_path / "none.pkl")


def test_a_checkpoint_finds_the_record_of_its_run_one_folder_up(tmp_path):
    from truckgym.agents.policy import config_path

    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "eval").mkdir()
    assert config_path(run / "checkpoints" / "model_100_steps.zip") is None
    (run / "config.yaml").write_text("algo: ppo\n")
    assert config_path(run / "model.zip") == run / "config.yaml"
    assert config_path(run / "checkpoints" / "model_100_steps.zip") == run / "config.yaml"
    assert config_path(run / "eval" / "best_model.zip") == run / "config.yaml"
    (run / "checkpoints" / "config.yaml").write_text("algo: sac\n")  # beside it comes first
    assert config_path(run / "checkpoints" / "x.zip") == run / "checkpoints" / "config.yaml"


def test_a_descent_model_acts_in_the_descent_mode_with_or_without_its_record(tmp_path):
    """A Box(3) model is a `descent` policy; a record that names a -v1 id without an action
    mode means the id's default (the env_kwargs of `truckgym train` usually name it)."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    import truckgym  # noqa: F401

    env = gym.make("truckgym/LongDownhill-v1")
    try:
        model = PPO("MlpPolicy", env, n_steps=16, batch_size=16, device="cpu")
    finally:
        env.close()
    (tmp_path / "bare").mkdir()
    model.save(tmp_path / "bare" / "model.zip")
    assert PolicyController.load(tmp_path / "bare" / "model.zip").action_mode == "descent"
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    model.save(run / "checkpoints" / "model_16_steps.zip")
    (run / "config.yaml").write_text(
        "algo: ppo\nenv: truckgym/LongDownhill-v1\nenv_kwargs: {}\naction_repeat: 10\n"
    )
    ctrl = PolicyController.load(run / "checkpoints" / "model_16_steps.zip")
    assert ctrl.action_mode == "descent" and ctrl.action_repeat == 10

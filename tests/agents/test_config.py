"""Hyperparameter files, overrides and the validated training config."""

from __future__ import annotations

import inspect
from importlib import resources

import pytest
import yaml

from truckgym.agents import config
from truckgym.agents.config import ALGOS, TrainConfig, parse_overrides, resolve_config
from truckgym.agents.train import algo_class, algo_kwargs
from truckgym.assets import asset
from truckgym.envs.registration import ENVIRONMENTS, VERSIONS, registered_ids

#: the packaged (algorithm, env id) pairs: every algorithm on the -v0 ids; PPO and SAC, the
#: long-downgrade reference policies, on LongDownhill-v1
PACKAGED = [(a, e) for e in sorted(ENVIRONMENTS) for a in ALGOS] + [
    (a, "truckgym/LongDownhill-v1") for a in ("ppo", "sac")
]


def test_every_packaged_file_is_named_by_a_registered_id():
    folder = resources.files("truckgym.assets").joinpath(config.HYPERPARAMS_DIR)
    files = sorted(p.name for p in folder.iterdir() if p.name.endswith(".yaml"))
    names = {config.env_name(e): e for e in registered_ids()}
    found = [(f.split("_", 1)[0], names.get(f.split("_", 1)[1][: -len(".yaml")])) for f in files]
    assert None not in {e for _, e in found}, files  # no file for an id that is not registered
    assert sorted(found) == sorted(PACKAGED)


@pytest.mark.parametrize(("algo", "env"), PACKAGED)
def test_a_packaged_file_per_algo_and_env_in_the_zoo_format(algo, env):
    doc = yaml.safe_load(asset(config.hyperparams_file(algo, env)).read_text())
    assert set(doc) == {env, "truckgym"}
    cfg = resolve_config(algo, env)
    assert cfg.algo == algo and cfg.env == env and cfg.timesteps > 0
    v1 = env in VERSIONS
    assert cfg.env_kwargs["action_mode"] == ("descent" if v1 else "target_speed")
    assert cfg.normalize is not None and cfg.normalize["norm_obs"] is True
    # every remaining key is a constructor argument of the SB3 class (what the zoo passes on)
    params = set(inspect.signature(algo_class(algo).__init__).parameters)
    assert set(algo_kwargs(cfg, 1)) <= params


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_v1_files_describe_the_long_downgrade_training_distribution(algo):
    """One env whose resets draw the scenario: the vehicles, payloads, grades, drops, surfaces
    and road classes of the long-downgrade suites, the stop on part of the episodes, and a
    time limit for the longest road (600 m at 3 %) at the suites' 22 km/h mean."""
    import gymnasium as gym

    cfg = resolve_config(algo, "truckgym/LongDownhill-v1")
    ekw = cfg.env_kwargs
    assert set(ekw["vehicle_choices"]) == {
        "rigid_6x4_exhaust",
        "rigid_6x4_retarder",
        "tractor_semitrailer_6axle",
    }
    assert ekw["payload_range"] == [0.5, 1.3] and ekw["slope_range"] == [0.03, 0.10]
    assert ekw["height_difference_range"] == [150, 600]
    assert set(ekw["adhesion_choices"]) == {"dry_asphalt", "wet_asphalt"}
    assert ekw["roughness_classes"] == ["A", "B", "C"]
    assert 0.2 <= ekw["emergency_stop_probability"] <= 0.4
    longest = 1720.0 + 600.0 / 0.03  # [m] the paper road besides the descent, the descent
    assert ekw["max_episode_steps"] >= 1.6 * longest  # 22 km/h at 10 Hz
    assert cfg.action_repeat == 10
    # gymnasium.make takes them as they are (what truckgym train's workers do)
    env = gym.make(cfg.env, **ekw)
    try:
        assert env.spec.max_episode_steps == ekw["max_episode_steps"]
        _, info = env.reset(seed=0)
        assert info["vehicle"]["name"] in ekw["vehicle_choices"] and "emergency_stop" in info
    finally:
        env.close()


def test_command_line_overrides_win():
    cfg = resolve_config(
        "ppo",
        "truckgym/LongDownhill-v0",
        timesteps=1000,
        seed=3,
        n_envs=1,
        hyperparams=["learning_rate=1e-4", "policy_kwargs.net_arch=[8, 8]"],
        env_kwargs=["slope=0.08", "roughness_class=C"],
    )
    assert (cfg.timesteps, cfg.seed, cfg.n_envs) == (1000, 3, 1)
    assert cfg.hyperparams["learning_rate"] == 1e-4
    assert cfg.hyperparams["policy_kwargs"]["net_arch"] == [8, 8]
    assert "log_std_init" in cfg.hyperparams["policy_kwargs"]  # the file's other keys stay
    assert cfg.env_kwargs["slope"] == 0.08 and cfg.env_kwargs["roughness_class"] == "C"
    assert cfg.env_kwargs["action_mode"] == "target_speed"  # the file's value stays
    assert cfg.action_repeat == 10  # from the zoo env_wrapper ActionRepeat
    assert resolve_config("ppo", "truckgym/LongDownhill-v0", action_repeat=1).action_repeat == 1


def test_only_the_action_repeat_wrapper_is_understood(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text("truckgym/LongDownhill-v0:\n  env_wrapper:\n    - gymnasium.wrappers.Foo: {}\n")
    with pytest.raises(ValueError, match=r"env_wrapper 'gymnasium\.wrappers\.Foo' is not"):
        resolve_config("ppo", "truckgym/LongDownhill-v0", config=path)


def test_overrides_parse_key_value_yaml_and_json():
    assert parse_overrides(["a=1", "b=[1, 2]", "c=text", "d.e=true"]) == {
        "a": 1,
        "b": [1, 2],
        "c": "text",
        "d": {"e": True},
    }
    assert parse_overrides('{"slope_range": [0.02, 0.1]}') == {"slope_range": [0.02, 0.1]}
    assert parse_overrides("{roughness_classes: [A, B]}") == {"roughness_classes": ["A", "B"]}
    assert parse_overrides({"x": 1}) == {"x": 1}
    with pytest.raises(ValueError, match="env_kwargs: expected key=value"):
        parse_overrides(["slope"], "env_kwargs")


def test_unknown_algo_is_named():
    with pytest.raises(ValueError, match="unknown algo 'dqn': choose one of ppo, sac, td3"):
        resolve_config("dqn", "truckgym/LongDownhill-v0")


def test_missing_config_file_is_named(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ValueError, match=f"config file '{missing}' does not exist"):
        resolve_config("ppo", "truckgym/LongDownhill-v0", config=missing)
    with pytest.raises(ValueError, match="no hyperparameter file for ppo on CartPole-v1"):
        resolve_config("ppo", "CartPole-v1")


def test_a_user_config_file(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("truckgym/LongDownhill-v0:\n  n_timesteps: 5000\n  n_steps: 32\n")
    cfg = resolve_config("ppo", "truckgym/LongDownhill-v0", config=path)
    assert cfg.timesteps == 5000 and cfg.hyperparams == {"n_steps": 32} and cfg.normalize is None
    path.write_text("other/Env-v0: {}\n")
    with pytest.raises(ValueError, match="has no section 'truckgym/LongDownhill-v0'"):
        resolve_config("ppo", "truckgym/LongDownhill-v0", config=path)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("timesteps", 0, "TrainConfig.timesteps must be an integer in"),
        ("seed", -1, "TrainConfig.seed must be an integer in"),
        ("n_envs", 1.5, "TrainConfig.n_envs must be an integer in"),
        ("vec_env", "ray", "TrainConfig.vec_env must be one of"),
        ("env_kwargs", [1], "TrainConfig.env_kwargs must be a mapping"),
        ("normalize", "yes please", "normalize must be a bool or a mapping"),
        ("hyperparams", {"seed": 1}, "must not set 'seed'"),
    ],
)
def test_bad_config_fields_are_named(field, value, match):
    kw = {"algo": "ppo", "env": "truckgym/LongDownhill-v0", "timesteps": 10, field: value}
    with pytest.raises(ValueError, match=match):
        TrainConfig(**kw)


def test_config_round_trip(tmp_path):
    cfg = resolve_config("sac", "truckgym/RandomHighway-v0", seed=7)
    back = TrainConfig.load(cfg.save(tmp_path / "config.yaml", versions={"x": "1"}))
    assert back == cfg


def test_worker_env_id():
    assert config.worker_env_id("truckgym/LongDownhill-v0") == "truckgym:truckgym/LongDownhill-v0"
    assert config.worker_env_id("truckgym:truckgym/LongDownhill-v0").count(":") == 1
    assert config.worker_env_id("CartPole-v1") == "CartPole-v1"

"""truckgym learnt-limits: the summary rules on synthetic runs (fast) and a tiny PPO model
trained here, run end to end against JTG and a sweep table (slow)."""

from __future__ import annotations

import csv
import math

import gymnasium
import numpy as np
import pytest

from truckgym.agents import policy
from truckgym.envs.observation import N_FEATURES
from truckgym.eval import learnt_limits as ll
from truckgym.eval import report as rp
from truckgym.eval import tables
from truckgym.eval.slope_table import CELL_COLUMNS


def _runs(speeds_by_slope, failed=()):
    return [
        {
            "slope_pct": s,
            "seed": k,
            "outcome": "failed" if (s, k) in failed else "completed",
            "settled_speed_kmh": v,
        }
        for s, vs in speeds_by_slope.items()
        for k, v in enumerate(vs)
    ]


def test_settled_speeds_summarise_per_slope_and_set_the_limits():
    runs = _runs(
        {
            2.0: [95, 100, 105],
            4.0: [78, 82, 80],
            6.0: [58, 60, 62],
            8.0: [40, 39, 41],
            10.0: [math.nan, 30, 31],
        },
        failed={(10.0, 0)},
    )
    rows = ll.per_slope(runs, (2.0, 4.0, 6.0, 8.0, 10.0))
    assert rows[0]["settled_median_kmh"] == 100 and rows[0]["settled_min_kmh"] == 95
    assert rows[4]["failure_rate"] == pytest.approx(1 / 3)
    assert rows[4]["settled_median_kmh"] == pytest.approx(30.5)  # the failed run has none
    lim = ll.policy_limits(rows, tolerance=2.0)
    assert lim[100.0].text() == "2"  # holds 100 at 2 % (median 100), 82 km/h at 4 %
    assert lim[80.0].text() == "4" and lim[60.0].text() == "6" and lim[40.0].text() == "8"
    assert lim[20.0].text() == "8"  # 10 % had a failure
    assert lim[120.0].text() == "< 2"
    assert lim[80.0].minus(tables.jtg_limits()[0][2].max_grade_pct) == "-1"  # JTG 80 km/h: 5 %


def test_policy_arguments_are_checked(tmp_path):
    with pytest.raises(ValueError, match="model"):
        ll.resolve_policy(str(tmp_path / "nothing.zip"), "ppo")
    (tmp_path / "model.zip").write_bytes(b"not a model")
    with pytest.raises(ValueError, match="algo"):
        ll.resolve_policy(str(tmp_path), "dqn-ish")
    (tmp_path / "config.yaml").write_text(
        "algo: sac\nenv_kwargs:\n  action_mode: target_speed\n  slope_range: [0.02, 0.1]\n"
    )
    p = ll.resolve_policy(str(tmp_path), None)
    assert p.algo == "sac" and dict(p.env_kwargs) == {"action_mode": "target_speed"}
    assert p.vecnormalize is None and p.path.endswith("model.zip")
    with pytest.raises(ValueError, match="does not load"):
        ll.with_action_mode(p)
    with pytest.raises(ValueError, match="seeds"):
        ll.run(model=str(tmp_path), seeds=0, out=str(tmp_path / "o"))
    with pytest.raises(ValueError, match="sweep"):
        ll.run(model=str(tmp_path), sweep=str(tmp_path / "missing.csv"), out=str(tmp_path / "o"))


def test_the_policy_holds_its_action_as_in_training(tmp_path, monkeypatch):
    (tmp_path / "model.zip").write_bytes(b"stand-in")
    (tmp_path / "config.yaml").write_text(
        "algo: ppo\naction_repeat: 10\nenv_kwargs:\n  action_mode: target_speed\n"
    )
    p = ll.resolve_policy(str(tmp_path), None)
    assert p.action_repeat == 10

    class Counting:  # stands in for the SB3 model: counts its calls
        action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (N_FEATURES,), np.float32)
        calls = 0

        def predict(self, obs, deterministic=True):
            Counting.calls += 1
            return np.array([-0.2], dtype=np.float32), None  # 50 km/h

    # the policy loads through PolicyController.load; only the SB3 zip reader is stood in for
    monkeypatch.setattr(policy, "load_model", lambda path, algo: Counting())
    monkeypatch.setattr(ll, "_LOADED", {})
    row = ll.run_policy(ll.PolicyRun(p, 6.0, 0, "B", "dry_asphalt", 2.0, None))
    assert Counting.calls == 2 and row["reason"] == "timeout"  # 20 env steps, 2 actions
    (tmp_path / "config.yaml").write_text("algo: ppo\naction_repeat: 0\n")
    with pytest.raises(ValueError, match=r"action_repeat .* must be an integer >= 1, got 0"):
        ll.resolve_policy(str(tmp_path), None)


def _sweep_csv(path):
    rows = [
        {
            "slope_pct": s,
            "speed_kmh": v,
            "outcome": "completed" if s <= 12 - v / 10 else "failed",
            "a_v": 0.3,
        }
        for s in (2, 4, 6, 8)
        for v in (40, 60, 80)
    ]
    return rp.write_csv(path, rows, CELL_COLUMNS)


@pytest.mark.slow
def test_a_tiny_ppo_model_end_to_end(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from truckgym.envs.downhill import LongDownhillEnv

    venv = VecNormalize(DummyVecEnv([lambda: LongDownhillEnv(action_mode="target_speed")]))
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    model.save(tmp_path / "model.zip")
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    venv.close()
    sweep = _sweep_csv(tmp_path / "sweep.csv")
    res = ll.run(
        model=str(tmp_path / "model.zip"),
        slopes=[4.0, 8.0],
        seeds=1,
        jobs=1,
        out=str(tmp_path / "out"),
        sweep=str(sweep),
    )
    assert [r["slope_pct"] for r in res["slopes"]] == [4.0, 8.0]
    for r in res["runs"]:
        assert r["outcome"] in ("completed", "failed") and r["reason"]
        if r["outcome"] == "completed":
            assert 10.0 <= r["settled_speed_kmh"] <= 110.0  # the target_speed action range
    with open(res["csv"], newline="") as fh:
        assert tuple(csv.DictReader(fh).fieldnames) == ll.SLOPE_COLUMNS
    assert set(res["limits"]) == {j.design_speed for j in tables.jtg_limits()[0]}
    assert res["sweep_limits"][80.0].text() == "4"  # the synthetic sweep: 80 km/h up to 4 %
    text = res["report"].read_text()
    assert "vecnormalize.pkl" in text and "'action_mode': 'target_speed'" in text
    assert tables.jtg_limits()[1] in text and "| 80 | 5 |" in text
    assert res["figures"]["limits"].is_file()

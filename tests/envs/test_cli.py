"""The bench-env and record commands run end to end in a short mode."""

from __future__ import annotations

import pytest
from PIL import Image

from truckgym import cli
from truckgym.envs import bench, record


def test_commands_are_wired():
    assert cli.COMMANDS["bench-env"][0] == "truckgym.envs.bench"
    assert cli.COMMANDS["record"][0] == "truckgym.envs.record"


def test_bench_runs_in_a_short_mode():
    res = bench.run(steps=15, vec_steps=0, resets=3)
    s = res["single"]
    assert s["steps_per_s"] > 0.0 and s["us_vehicle"] > 0.0 and s["us_comfort"] > 0.0
    assert s["us_per_step_timed"] >= s["us_vehicle"]
    assert s["steps_per_s"] >= s["steps_per_s_median"]  # the best round of the timing rounds
    assert res["reset_same_ms"] > 0.0 and res["reset_changed_ms"] > 0.0


@pytest.mark.slow
def test_bench_vec_env_runs():
    res = bench.run(steps=10, vec_steps=10, resets=0)
    assert res["vec2_steps_per_s"] > 0.0


@pytest.mark.isolated  # PyBullet keeps every terrain mesh: in a fork they go with it
def test_record_writes_a_gif(tmp_path):
    path = record.run(out=str(tmp_path / "ep.gif"), steps=8, every=4, policy="coast")
    with Image.open(path) as im:
        assert im.n_frames == 3 and im.size == (480, 270)
    with pytest.raises(ValueError, match="policy must be one of"):
        record.run(out=str(tmp_path / "x.gif"), policy="drunk")
    with pytest.raises(ValueError, match="target_speed must be in"):
        record.run(out=str(tmp_path / "x.gif"), target_speed=200.0)


def test_cli_parses_both_commands(tmp_path, capsys):
    parser = cli.build_parser()
    args = parser.parse_args(["record", "--out", str(tmp_path / "a.gif"), "--steps", "2"])
    assert args.steps == 2 and args.policy == "cruise"
    args = parser.parse_args(["bench-env", "--steps", "5", "--resets", "0"])
    assert args.steps == 5 and args.vec_steps == 500

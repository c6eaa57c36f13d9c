"""``truckgym benchmark`` end to end on the quick suite: outputs, table = CSV, bad input."""

from __future__ import annotations

import csv

import pytest

from truckgym import cli
from truckgym.agents import benchmark
from truckgym.agents.benchmark import COLUMNS, load_suite

QUICK = "cruise:60,jtg,truckgym.agents.controllers:PedalCruise:40"


def _table(md: str) -> list[list[str]]:
    lines = [ln for ln in md.splitlines() if ln.startswith("|")]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in lines if "---" not in ln]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    res = benchmark.run(
        controllers=QUICK, quick=True, jobs=1, reps=500, out=str(out), progress=False
    )
    return res, out


def test_every_controller_drives_every_scenario(quick_run):
    _, out = quick_run
    for name in ("episodes.csv", "summary.csv", "summary.md", "benchmark.png"):
        assert (out / name).is_file(), name
    with (out / "episodes.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    specs = QUICK.split(",")
    assert len(rows) == 2 * len(specs)
    assert {(r["controller"], r["scenario"]) for r in rows} == {
        (c, str(i)) for c in specs for i in (0, 1)
    }
    # the same seeded episodes for everyone: same scenario -> same seed and env arguments
    for i in ("0", "1"):
        mine = [r for r in rows if r["scenario"] == i]
        assert len({(r["seed"], r["label"], r["env"]) for r in mine}) == 1
    assert all(r["end"] == "time_limit" and int(r["steps"]) == 100 for r in rows)


def test_the_table_matches_the_csv(quick_run):
    res, out = quick_run
    table = _table((out / "summary.md").read_text())
    with (out / "summary.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert table[0] == [h for _, h, _ in COLUMNS]
    assert rows[0] == [n for n, _, _ in COLUMNS]
    assert table[1:] == rows[1:]
    assert [r[0] for r in rows[1:]] == QUICK.split(",")
    # and the summary follows from the episodes
    with (out / "episodes.csv").open() as fh:
        eps = list(csv.DictReader(fh))
    for s in res["summary"]:
        mine = [e for e in eps if e["controller"] == s["controller"]]
        assert s["mean_return"] == pytest.approx(sum(float(e["return"]) for e in mine) / 2)
        assert s["max_ltr"] == max(float(e["max_ltr"]) for e in mine)
        assert s["time_limit"] == 2 and s["failures"] == "-" and s["completion_rate"] == 0.0


def test_suites_are_seeded_and_complete():
    std = load_suite("standard")
    assert len(std) == 5 * 3 * 2 + 3 * 2
    assert [s.seed for s in std] == list(range(1000, 1000 + len(std)))
    slopes = {s.kwargs["slope"] for s in std if "slope" in s.kwargs}
    assert slopes == {0.02, 0.04, 0.06, 0.08, 0.10}
    assert {s.kwargs["adhesion"] for s in std} == {"dry_asphalt", "wet_asphalt"}
    assert {s.kwargs["roughness_class"] for s in std} == {"A", "B", "C"}
    assert {s.env for s in std} == {"truckgym/LongDownhill-v0", "truckgym/RandomHighway-v0"}
    assert len(load_suite("quick")) == 2


def test_bad_input_is_named(tmp_path):
    with pytest.raises(ValueError, match="unknown controller 'autopilot'"):
        benchmark.run(controllers="cruise:60,autopilot", quick=True, out=str(tmp_path))
    with pytest.raises(ValueError, match="unknown suite 'hard'"):
        benchmark.run(controllers="cruise:60", suite="hard", out=str(tmp_path))
    with pytest.raises(ValueError, match=r"suite file 'nope\.yaml' does not exist"):
        benchmark.run(controllers="cruise:60", suite="nope.yaml", out=str(tmp_path))
    with pytest.raises(ValueError, match=r"model file .*missing\.zip' does not exist"):
        benchmark.run(controllers=f"sb3:{tmp_path / 'missing.zip'}", quick=True, out=str(tmp_path))
    with pytest.raises(ValueError, match="jobs must be an integer >= 1"):
        benchmark.run(controllers="cruise:60", quick=True, jobs=0, out=str(tmp_path))
    with pytest.raises(ValueError, match="controllers must not repeat"):
        benchmark.run(controllers="jtg,jtg", quick=True, out=str(tmp_path))


def test_a_model_for_another_observation_space_fails_the_benchmark(tmp_path):
    from stable_baselines3 import PPO

    PPO("MlpPolicy", "Pendulum-v1", n_steps=16, batch_size=16, device="cpu").save(
        tmp_path / "pendulum.zip"
    )
    with pytest.raises(ValueError, match=r"pendulum.zip' was trained on observation space"):
        benchmark.run(
            controllers=f"sb3:{tmp_path / 'pendulum.zip'}",
            quick=True,
            jobs=1,
            max_steps=5,
            out=str(tmp_path),
        )


def test_the_cli_runs(tmp_path):
    cli.main(
        [
            "benchmark",
            "--controllers",
            "cruise:70",
            "--quick",
            "--max-steps",
            "10",
            "--jobs",
            "1",
            "--out",
            str(tmp_path),
            "--no-progress",
            "-q",
        ]
    )
    with (tmp_path / "episodes.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["steps"]) for r in rows] == [10, 10]


@pytest.mark.slow
def test_parallel_jobs_give_the_same_results(quick_run, tmp_path):
    res, _ = quick_run
    par = benchmark.run(
        controllers=QUICK, quick=True, jobs=2, reps=500, out=str(tmp_path), progress=False
    )
    assert par["table"] == res["table"]


def test_the_episodes_report_their_vehicle(quick_run):
    _, out = quick_run
    with (out / "episodes.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    # the quick suite names no vehicle: the envs' default at rated payload
    assert {(r["vehicle"], float(r["payload"])) for r in rows} == {("rigid_6x4_retarder", 1.0)}
    assert "`rigid_6x4_retarder` at payload 1" in (out / "summary.md").read_text()


def test_vehicle_and_payload_override_every_scenario(tmp_path):
    from truckgym.agents.benchmark import Scenario, with_vehicle

    sc = Scenario(
        3,
        "truckgym/LongDownhill-v0",
        {"slope": 0.06, "vehicle_choices": ["rigid_6x4_retarder"], "payload_range": [0.2, 1.0]},
        7,
    )
    assert with_vehicle(sc) == sc
    got = with_vehicle(sc, "rigid_6x4_exhaust", 0.5)
    assert got.kwargs == {"slope": 0.06, "vehicle": "rigid_6x4_exhaust", "payload": 0.5}
    assert (got.index, got.env, got.seed) == (3, sc.env, 7)
    res = benchmark.run(
        controllers="cruise:60",
        quick=True,
        max_steps=5,
        jobs=1,
        out=str(tmp_path),
        progress=False,
        vehicle="rigid_6x4_exhaust",
        payload=0.5,
    )
    assert {(r["vehicle"], r["payload"]) for r in res["rows"]} == {("rigid_6x4_exhaust", 0.5)}
    with (tmp_path / "episodes.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert all(r["vehicle"] == "rigid_6x4_exhaust" and float(r["payload"]) == 0.5 for r in rows)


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
def test_a_bad_vehicle_fails_the_benchmark_before_any_episode(tmp_path, kwargs, name):
    # the suite file is missing too: the vehicle is checked first, before anything is loaded
    with pytest.raises(ValueError, match=name):
        benchmark.run(
            controllers="cruise:60",
            suite=str(tmp_path / "nope.yaml"),
            out=str(tmp_path / "out"),
            **kwargs,
        )
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------------------ statistics
NEW = (
    "runs",
    "iqm_return",
    "iqm_return_low",
    "iqm_return_high",
    "finished_rate",
    "brake_limit_violations",
    "brake_failures",
    "emergency_stops",
    "stop_overruns",
    "max_stop_overrun_m",
    "iqm_runs_low",
    "iqm_runs_high",
)


def test_the_new_columns_are_appended(quick_run):
    _, out = quick_run
    with (out / "summary.csv").open() as fh:
        head = next(csv.reader(fh))
    assert tuple(head[-len(NEW) :]) == NEW
    assert head[: -len(NEW)][:3] == ["controller", "episodes", "completion_rate"]
    with (out / "episodes.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[-8:] == [
        "run",
        "run_spec",
        "brake_limit_exceeded",
        "emergency_stop",
        "stop_overrun_m",
        "stop_margin_m",
        "oracle_speed_kmh",
        "max_brake_temperature_drive",
    ]


AUTO = "oracle:lo=40:hi=60:step=20:refine=1"
LOW = f"{AUTO}:gear=low"


def test_the_descent_baselines_and_the_oracle_on_held_out_scenarios(tmp_path):
    # two held-out scenarios (one with the emergency stop), 15 control steps each
    res = benchmark.run(
        controllers=f"cruise_jtg,gsrs,model,{AUTO},{LOW}",
        suite="long_downgrade",
        scenario_ids="0,54",
        max_steps=15,
        jobs=1,
        reps=200,
        out=str(tmp_path),
        progress=False,
    )
    summary = {s["controller"]: s for s in res["summary"]}
    assert list(summary) == ["cruise_jtg", "gsrs", "model", AUTO, LOW]
    for s in summary.values():
        assert s["episodes"] == 2 and s["runs"] == 1
        assert s["iqm_return_low"] <= s["iqm_return"] <= s["iqm_return_high"]
        assert s["iqm_return"] == pytest.approx(s["mean_return"])  # 2 values: nothing trimmed
        assert s["finished_rate"] == 0.0 and s["emergency_stops"] == 0  # cut before the stop
    # each oracle: 40 and 60 km/h, then 50; its episode is the best of its own cruises
    tried = res["oracle"]
    for spec in (AUTO, LOW):
        assert sorted({t["speed_kmh"] for t in tried if t["oracle"] == spec}) == [40.0, 50.0, 60.0]
    for r in (r for r in res["rows"] if r["controller"].startswith("oracle")):
        key = (r["controller"], r["scenario"])
        mine = [t for t in tried if (t["oracle"], t["scenario"]) == key]
        best = max(mine, key=lambda t: t["return"])
        assert r["oracle_speed_kmh"] == best["speed_kmh"] and r["return"] == best["return"]
    # the low gear's search drives cruise_low (the held "down" request), not the AMT's cruise
    returns = {(t["oracle"], t["scenario"], t["speed_kmh"]): t["return"] for t in tried}
    assert all(returns[(LOW, k, v)] != returns[(AUTO, k, v)] for (_, k, v) in returns)
    assert (tmp_path / "oracle.csv").is_file()
    # deterministic statistics: the same table again from the same episodes
    again = benchmark.summarise(res["rows"], list(summary), reps=200)
    assert [benchmark.format_row(r) for r in again] == [
        benchmark.format_row(r) for r in res["summary"]
    ]
    assert [r["iqm_return_low"] for r in again] == [r["iqm_return_low"] for r in res["summary"]]


def test_a_learnt_controller_with_several_seeds(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import PPO

    from truckgym.agents.benchmark import expand_runs

    env = gym.make("truckgym/LongDownhill-v1", slope=0.08, descent_length=500.0)
    for seed in (1, 2):
        d = tmp_path / f"ppo_s{seed}"
        d.mkdir()
        PPO("MlpPolicy", env, n_steps=16, batch_size=16, seed=seed, device="cpu").save(
            d / "model.zip"
        )
    env.close()
    spec = f"sb3:{tmp_path}/ppo_s*:action_mode=descent"
    assert expand_runs(spec) == [
        f"sb3:{tmp_path}/ppo_s{k}/model.zip:action_mode=descent" for k in (1, 2)
    ]
    assert expand_runs("cruise:60") == ["cruise:60"]
    with pytest.raises(ValueError, match="matches no model"):
        expand_runs(f"sb3:{tmp_path}/none_*")
    res = benchmark.run(
        controllers=f"{spec},cruise_jtg",
        suite="long_downgrade",
        scenario_ids="3,4",
        max_steps=5,
        jobs=1,
        reps=100,
        out=str(tmp_path / "out"),
        progress=False,
    )
    s = res["summary"][0]
    assert s["controller"] == spec and s["runs"] == 2 and s["episodes"] == 4
    assert [(r["controller"], r["run"]) for r in res["seeds"]] == [(spec, 0), (spec, 1)]
    assert res["summary"][1]["runs"] == 1
    text = (tmp_path / "out" / "summary.md").read_text()
    assert "## Per seed" in text and (tmp_path / "out" / "seeds.csv").is_file()
    # the seeds' own interval, and the deterministic baseline's exact IQM over runs
    assert s["iqm_runs_low"] <= s["iqm_return"] <= s["iqm_runs_high"]
    b = res["summary"][1]
    assert b["iqm_runs_low"] == b["iqm_return"] == b["iqm_runs_high"]
    # P(learnt > cruise_jtg) from the episodes: 2 runs x 2 scenarios against 1 run
    (imp,) = res["improvement"]
    assert (imp["controller"], imp["other"], imp["scenarios"]) == (spec, "cruise_jtg", 2)
    ret = {(r["controller"], r["run"], r["scenario"]): r["return"] for r in res["rows"]}
    pairs = [
        (ret[(spec, k, t)] > ret[("cruise_jtg", 0, t)])
        + 0.5 * (ret[(spec, k, t)] == ret[("cruise_jtg", 0, t)])
        for k in (0, 1)
        for t in (3, 4)
    ]
    assert imp["probability"] == pytest.approx(sum(pairs) / 4)
    assert imp["probability_low"] <= imp["probability"] <= imp["probability_high"]
    assert "## Probability of improvement" in text
    assert (tmp_path / "out" / "improvement.csv").is_file()


def test_the_cli_takes_a_subset(tmp_path):
    cli.main(
        [
            "benchmark",
            "--controllers",
            "gsrs",
            "--suite",
            "long_downgrade_heldout",
            "--groups",
            "1",
            "--scenarios",
            "2",
            "--max-steps",
            "3",
            "--reps",
            "50",
            "--jobs",
            "1",
            "--out",
            str(tmp_path),
            "--no-progress",
            "-q",
        ]
    )
    with (tmp_path / "episodes.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["scenario"]) for r in rows] == [36, 45]


@pytest.mark.slow
def test_whole_short_descents_with_the_emergency_stop(tmp_path):
    suite = tmp_path / "short.yaml"
    suite.write_text(
        "seed: 7\n"
        "groups:\n"
        "  - env: truckgym/LongDownhill-v1\n"
        "    kwargs: {descent_length: 500, slope: 0.08, max_episode_steps: 4000}\n"
        "    grid:\n"
        "      emergency_stop_at: [null, bottom]\n"
    )
    res = benchmark.run(
        controllers="cruise_jtg,gsrs,model",
        suite=str(suite),
        jobs=2,
        reps=200,
        out=str(tmp_path / "out"),
        progress=False,
    )
    for s in res["summary"]:
        assert s["finished_rate"] == 100.0 and s["brake_failures"] == 0
        assert s["emergency_stops"] == 1 and s["completion_rate"] == 50.0
    stop = [r for r in res["rows"] if r["emergency_stop"]]
    assert len(stop) == 3 and all(r["end"] == "emergency_stop" for r in stop)
    assert all(r["stop_overrun_m"] >= 0.0 for r in stop)


def _without_wall(rows) -> str:
    """The rows but their wall times, as JSON text: NaN is equal to itself there."""
    import json

    return json.dumps([{k: v for k, v in r.items() if k != "wall_s"} for r in rows])


def test_a_stopped_benchmark_resumes_from_its_episode_log(tmp_path, monkeypatch):
    """Every episode goes to episodes.jsonl as it ends; --resume drives only the missing ones
    (a cut-off last line included) and gives the same rows as the whole run; a changed model
    file, or a run without --resume, drives again."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    env = gym.make("truckgym/LongDownhill-v1", slope=0.08, descent_length=500.0)
    model = tmp_path / "m" / "model.zip"
    model.parent.mkdir()
    PPO("MlpPolicy", env, n_steps=16, batch_size=16, seed=1, device="cpu").save(model)
    env.close()
    kw = {
        "controllers": f"cruise_jtg,sb3:{model}:action_mode=descent,oracle:lo=40:hi=60:step=20",
        "suite": "long_downgrade",
        "scenario_ids": "3,60",
        "max_steps": 5,
        "jobs": 1,
        "reps": 100,
        "out": str(tmp_path / "out"),
        "progress": False,
    }
    whole = benchmark.run(**kw)
    log = tmp_path / "out" / benchmark.EPISODE_LOG
    lines = log.read_text().splitlines()
    assert len(lines) == 2 * 2 + len(whole["oracle"])  # cruise and model, the oracle's cruises
    # a stop after three episodes, in the middle of writing the fourth
    log.write_text("\n".join(lines[:3]) + "\n" + lines[3][:40])
    driven = []
    real = benchmark.run_episode

    def counting(spec, sc):
        driven.append((spec, sc.index))
        return real(spec, sc)

    monkeypatch.setattr(benchmark, "run_episode", counting)
    again = benchmark.run(**kw, resume=True)
    assert len(driven) == len(lines) - 3
    assert _without_wall(again["rows"]) == _without_wall(whole["rows"])
    assert again["oracle"] == whole["oracle"]
    assert "3 taken from the resumed log" in (tmp_path / "out" / "summary.md").read_text()
    assert len(log.read_text().splitlines()) == len(lines) + 1  # the cut line stays, ignored
    # nothing left to drive
    driven.clear()
    benchmark.run(**kw, resume=True)
    assert driven == []
    # another model file under the same path: its episodes are driven again, the rest reused
    env = gym.make("truckgym/LongDownhill-v1", slope=0.08, descent_length=500.0)
    PPO("MlpPolicy", env, n_steps=16, batch_size=16, seed=2, device="cpu").save(model)
    env.close()
    benchmark.run(**kw, resume=True)
    assert sorted(driven) == [(f"sb3:{model}:action_mode=descent", i) for i in (3, 60)]
    # without --resume the log starts again
    driven.clear()
    benchmark.run(**kw)
    assert len(driven) == len(lines)
    assert len(log.read_text().splitlines()) == len(lines)

"""``--vehicle`` and ``--payload`` of the evaluator: the per-step runs build the case's truck,
bad values are named before any run, every command's parser takes them."""

from __future__ import annotations

import pytest

from truckgym import cli
from truckgym.envs.vehicle.config import PAPER_VEHICLE, VehicleConfig
from truckgym.envs.vehicle.params import G
from truckgym.eval import comfort, model_check, paper, safety
from truckgym.eval import learnt_limits as ll
from truckgym.eval.runs import DriveCase, RoadCase, record_run

#: (argument, bad value, what the error names)
BAD = [
    ("vehicle", "no_such_truck", "vehicle"),
    ("vehicle", "missing.toml", "vehicle"),
    ("payload", 1.6, "payload"),
    ("payload", -0.1, "payload"),
    ("payload", "heavy", "payload"),
]


@pytest.mark.parametrize(("arg", "value", "name"), BAD)
def test_bad_drive_case_vehicles_name_the_field(arg, value, name):
    with pytest.raises(ValueError, match=name):
        DriveCase(RoadCase(), 40.0, **{arg: value})


def test_drive_case_defaults_to_the_paper_vehicle():
    case = DriveCase(RoadCase(), 40.0, payload=0.5)
    assert case.vehicle == PAPER_VEHICLE == "rigid_6x4_exhaust" and case.payload == 0.5
    assert case.vehicle_config == VehicleConfig.from_preset(PAPER_VEHICLE, 0.5)


def test_a_run_builds_the_case_vehicle_at_its_payload():
    case = DriveCase(
        RoadCase("straight", 0.0, "B", length=200.0),
        40.0,
        stop_station=60.0,
        vehicle="rigid_6x4_retarder",
        payload=0.5,
    )
    rec = record_run(case)
    cfg = VehicleConfig.from_preset("rigid_6x4_retarder", 0.5)
    assert rec.completed
    assert rec.vehicle["name"] == "rigid_6x4_retarder" and rec.vehicle["payload"] == 0.5
    assert rec.vehicle["gross_mass"] == pytest.approx(cfg.gross_mass) and cfg.gross_mass < 20e3
    # the tires carry this truck, not the rated 25 t
    assert rec.fz.sum(axis=1).mean() == pytest.approx(cfg.gross_mass * G, rel=0.02)


def test_the_exhaust_truck_brakes_on_its_drums_where_the_retarder_holds():
    """8 % down at 60 km/h: 19.6 kN of grade force; the 400 kW retarder holds it, the exhaust
    brake (11.4 kN design capacity) leaves the rest to the service brakes."""
    road = RoadCase("straight", 8.0, None, length=300.0)  # 200 m level, then the descent
    t = {}
    for v in ("rigid_6x4_retarder", "rigid_6x4_exhaust"):
        rec = record_run(DriveCase(road, 60.0, stop_station=400.0, vehicle=v, physics_hz=120.0))
        assert rec.completed and rec.vehicle["name"] == v
        t[v] = rec.brake_temperature[-1] - rec.brake_temperature[0]
    assert t["rigid_6x4_retarder"] < 1.0 and t["rigid_6x4_exhaust"] > 5.0


_RUNS = {
    "comfort": lambda out, **kw: comfort.run(out=out, speeds=[40.0], classes=["B"], jobs=1, **kw),
    "safety": lambda out, **kw: safety.run(out=out, speeds=[40.0], slopes=[4.0], jobs=1, **kw),
    "model-check": lambda out, **kw: model_check.run(out=out, seeds=1, duration=20.0, **kw),
    "paper all": lambda out, **kw: paper.run("all", out=out, jobs=1, **kw),
    # a model that is not there: the vehicle is checked first
    "learnt-limits": lambda out, **kw: ll.run(model=out + "/nothing.zip", out=out, **kw),
}


@pytest.mark.parametrize("command", list(_RUNS))
@pytest.mark.parametrize(("arg", "value", "name"), BAD)
def test_bad_vehicles_fail_before_any_run(tmp_path, command, arg, value, name):
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=name):
        _RUNS[command](str(out), **{arg: value})
    assert not out.exists()  # nothing written, nothing run


@pytest.mark.parametrize(
    "argv",
    [
        ["paper", "comfort"],
        ["paper", "safety"],
        ["paper", "model-check"],
        ["paper", "all"],
        ["learnt-limits"],
        ["benchmark"],
        ["train"],
    ],
)
def test_every_command_parses_vehicle_and_payload(argv):
    parser = cli.build_parser()
    args = parser.parse_args([*argv, "--vehicle", "rigid_6x4_retarder", "--payload", "0.5"])
    assert args.vehicle == "rigid_6x4_retarder" and args.payload == 0.5
    args = parser.parse_args(argv)
    if argv[0] == "paper":  # the paper's kind of truck, fully loaded
        assert (args.vehicle, args.payload) == (PAPER_VEHICLE, 1.0)
    else:  # the policy's, the scenario's or the config's own
        assert (args.vehicle, args.payload) == (None, None)


def test_paper_all_passes_the_vehicle_to_every_experiment(tmp_path, monkeypatch):
    seen = {}
    for name, (module_name, _) in paper.EXPERIMENTS.items():
        import importlib

        module = importlib.import_module(module_name)
        monkeypatch.setattr(module, "run", lambda _n=name, **kw: seen.setdefault(_n, kw))
    res = paper.run("all", out=str(tmp_path), vehicle="rigid_6x4_retarder", payload=0.5, jobs=1)
    assert set(seen) == set(paper.EXPERIMENTS)
    for kw in seen.values():
        assert kw["vehicle"] == "rigid_6x4_retarder" and kw["payload"] == 0.5
    assert "`rigid_6x4_retarder` (18.9 t at payload 0.5, retarder" in res["report"].read_text()


def test_learnt_limits_takes_the_policy_vehicle_unless_told(tmp_path):
    (tmp_path / "model.zip").write_bytes(b"stand-in")
    (tmp_path / "config.yaml").write_text(
        "algo: ppo\nenv_kwargs:\n  action_mode: target_speed\n  vehicle: rigid_6x4_exhaust\n"
        "  vehicle_choices: [rigid_6x4_exhaust, rigid_6x4_retarder]\n"
        "  payload_range: [0.2, 1.2]\n  slope_range: [0.02, 0.1]\n"
    )
    p = ll.resolve_policy(str(tmp_path), None)
    assert set(dict(p.env_kwargs)) == {"action_mode", "vehicle", "vehicle_choices", "payload_range"}
    assert ll.with_vehicle(p) == p  # nothing given: the policy's own
    assert "drawn per episode" in ll.vehicle_note(p.env_kwargs)
    q = dict(ll.with_vehicle(p, "rigid_6x4_retarder", 0.5).env_kwargs)
    assert q == {"action_mode": "target_speed", "vehicle": "rigid_6x4_retarder", "payload": 0.5}
    assert ll.vehicle_note(tuple(q.items())).startswith("`rigid_6x4_retarder` (18.9 t")
    q = dict(ll.with_vehicle(p, payload=0.5).env_kwargs)  # the vehicle draw stays
    assert q["payload"] == 0.5 and "payload_range" not in q and "vehicle_choices" in q
    with pytest.raises(ValueError, match="payload"):
        ll.with_vehicle(p, payload=3.0)


def test_learnt_limits_runs_drive_the_given_vehicle(tmp_path, monkeypatch):
    import gymnasium
    import numpy as np

    from truckgym.agents import policy
    from truckgym.envs.observation import N_FEATURES

    (tmp_path / "model.zip").write_bytes(b"stand-in")
    (tmp_path / "config.yaml").write_text("algo: ppo\nenv_kwargs:\n  action_mode: target_speed\n")
    p = ll.with_vehicle(ll.resolve_policy(str(tmp_path), None), "rigid_6x4_exhaust", 0.5)

    class Hold:  # stands in for the SB3 model
        action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (N_FEATURES,), np.float32)

        def predict(self, obs, deterministic=True):
            return np.array([-0.2], dtype=np.float32), None

    monkeypatch.setattr(policy, "load_model", lambda path, algo: Hold())
    monkeypatch.setattr(ll, "_LOADED", {})
    row = ll.run_policy(ll.PolicyRun(p, 6.0, 0, "B", "dry_asphalt", 1.0, None))
    assert row["vehicle"] == "rigid_6x4_exhaust" and row["payload"] == 0.5
    assert set(row) == set(ll.RUN_COLUMNS)

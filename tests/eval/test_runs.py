"""The paper experiments' runs: the env's own episode with a record of every physics step
(slow parts drive the env; the recorder, the cases and the windows' metrics need no PyBullet)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from truckgym.eval import runs
from truckgym.eval.runs import DriveCase, RoadCase, record_run, seat_values


def test_a_run_records_every_physics_step_at_the_cruise_speed():
    case = DriveCase(
        RoadCase("straight", 0.0, "B", length=400.0), 60.0, stop_station=200.0, hubs=True
    )
    rec = record_run(case)
    assert rec.completed and rec.reason == "end"
    n = len(rec.speed)
    assert rec.fx.shape == rec.fz.shape == rec.wheel_inclination.shape == (n, 6)
    assert rec.hub_velocity.shape == (n, 6, 3) and rec.seat.shape == (n, 3)
    assert n == pytest.approx((200.0 - 20.0) / (60 / 3.6) * rec.fs, rel=0.05)
    assert np.all(np.diff(rec.station) > 0) and rec.station[-1] >= 200.0
    # the first seconds include the driveline's start (gear selection, the PI loop settling)
    assert rec.speed.mean() * 3.6 == pytest.approx(60.0, abs=2.5)
    # the tires carry the truck: sum of F_z = its weight (25 t) within 2 %
    assert rec.fz.sum(axis=1).mean() == pytest.approx(25000 * 9.80665, rel=0.02)
    # hubs move with the truck
    assert np.linalg.norm(rec.hub_velocity[:, 0, :2], axis=1).mean() == pytest.approx(
        rec.speed.mean(), rel=0.01
    )
    v = seat_values(rec, rec.window(50.0, 200.0))
    assert 0.05 < v["a_v"] < 2.0 and v["comfort_label"]
    s = rec.safety(rec.window(50.0, 200.0))  # the metrics library over the window
    assert s.tires.rms_fz == pytest.approx(
        np.sqrt(np.mean(rec.fz[rec.window(50.0, 200.0)] ** 2, axis=0)), rel=1e-9
    )
    assert len(s.rms_wheel_roll) == 6 and s.rms_roll > 0.0


def test_a_run_is_the_env_on_the_road_of_its_seed():
    """The record is the env's own episode: its road seed (reset option), its start and its end
    (the same seed twice gives the same record; another seed another road)."""
    road = RoadCase("straight", 0.0, "C", length=300.0)
    a = record_run(DriveCase(road, 50.0, road_seed=3, stop_station=80.0))
    b = record_run(DriveCase(road, 50.0, road_seed=3, stop_station=80.0))
    c = record_run(DriveCase(road, 50.0, road_seed=4, stop_station=80.0))
    assert a.completed and np.array_equal(a.seat, b.seat) and not np.array_equal(a.seat, c.seat)
    # placed at 20 m, coasted 0.2 s at 50 km/h before the first recorded step
    assert a.station[0] == pytest.approx(20.0 + 0.2 * 50.0 / 3.6, abs=0.2)
    assert a.station[-1] >= 80.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"speed_kmh": 200.0}, "speed_kmh"),
        ({"tire_model": "slick"}, "tire_model"),
        ({"stop_station": 10.0}, "stop_station"),
    ],
)
def test_bad_drive_cases_name_the_field(kwargs, name):
    base = {"road": RoadCase(), "speed_kmh": 40.0}
    with pytest.raises(ValueError, match=name):
        DriveCase(**{**base, **kwargs})
    with pytest.raises(ValueError, match="roughness_class"):
        RoadCase(roughness_class="Q")


def _state(k):
    """A stand-in VehicleState of sub-step ``k`` (the fields the recorder reads)."""
    t = SimpleNamespace(
        fx=np.full(6, k),
        fy=np.ones(6),
        fz=np.full(6, 4e4),
        mz=np.zeros(6),
        slip_ratio=np.zeros(6),
        slip_angle=np.full(6, 0.01),
    )
    return SimpleNamespace(
        speed=10.0,
        sideslip=0.001,
        roll=0.002,
        accel_lat=0.5,
        yaw_rate=0.01,
        brake_temperature=np.arange(6.0) + k,
        seat_accel=np.array([0, 0, k]),
        ltr_axle=np.zeros(3),
        yaw=0.0,
        tires=t,
    )


def test_the_recorder_dead_reckons_the_station_between_the_drivers_ticks():
    rec = runs._Recorder(10, 0.01, None)
    rec.at_tick(None, {"station": 20.0})
    for k in range(3):
        rec(_state(k))
    rec.at_tick(None, {"station": 21.0})  # the follower's station at the tick
    for k in range(3, 5):
        rec(_state(k))
    r = rec.record("case", 100.0, "end", {"name": "x"})
    assert r.station.tolist() == pytest.approx([20.0, 20.1, 20.2, 21.0, 21.1])
    assert r.fx[:, 0].tolist() == [0, 1, 2, 3, 4] and r.seat[:, 2].tolist() == [0, 1, 2, 3, 4]
    assert r.brake_temperature.tolist() == [5, 6, 7, 8, 9]  # the hottest drum
    assert r.hub_velocity is None and r.completed and r.vehicle == {"name": "x"}
    assert r.window(20.05, 21.05).tolist() == [False, True, True, True, False]


def test_a_windows_safety_comes_from_the_metrics_library_without_non_finite_samples():
    rec = runs._Recorder(10, 0.01, None)
    for k in range(6):
        rec(_state(k))
    r = rec.record("case", 100.0, "numerical", {})
    r.roll[-1] = math.nan  # a numerical end's last sample
    s = r.safety(np.ones(6, dtype=bool))
    assert s.n_samples == 5 and s.tires.rms_fx[0] == pytest.approx(
        math.sqrt(np.mean(np.arange(5.0) ** 2))
    )
    assert s.rms_roll == pytest.approx(0.002) and s.rms_slip_angle == (pytest.approx(0.01),) * 6
    assert s.rms_wheel_roll is None  # no hubs recorded


def test_seat_values_weight_the_whole_record_and_take_the_window():
    rec = runs._Recorder(2400, 1 / 240, None)
    rng = np.random.default_rng(0)
    for _ in range(2400):
        s = _state(0)
        s.seat_accel = rng.normal(0.0, 0.3, 3)
        rec(s)
    r = rec.record("case", 240.0, "end", {})
    mask = np.zeros(2400, dtype=bool)
    mask[1200:] = True
    v = seat_values(r, mask)
    assert v["a_v"] == pytest.approx(math.sqrt(v["a_w_x"] ** 2 + v["a_w_y"] ** 2 + v["a_w_z"] ** 2))
    assert 0.05 < v["a_v"] < 1.0 and v["comfort_label"]
    assert math.isnan(seat_values(r, np.zeros(2400, dtype=bool))["a_v"])


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"road_seed": -1}, "road_seed"),
        ({"road_seed": 1.5}, "road_seed"),
        ({"stop_station": 20.0}, "stop_station"),
    ],
)
def test_bad_cases_name_the_field(kwargs, name):
    with pytest.raises(ValueError, match=name):
        DriveCase(RoadCase(), 40.0, **kwargs)
    with pytest.raises(ValueError, match="slope_pct"):
        RoadCase(slope_pct=13.0)

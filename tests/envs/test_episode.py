"""The episode's consumers of a control step without PyBullet: termination and the metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from truckgym.envs.episode import Episode, episode_params, termination
from truckgym.envs.metrics.iso2631 import ComfortMeter

HZ = 240.0  # [Hz]


def _episode(**kw) -> Episode:
    args = {
        "road_length": 1000.0,
        "lane_width": 3.75,
        "downhill": (200.0, 800.0),
        "brake_limit": 260.0,
        "brake_failure": 455.0,
        "comfort": ComfortMeter(HZ, running_chunks=10),
        "n_wheels": 6,
        "physics_hz": HZ,
    }
    args.update(kw)
    return Episode(episode_params(), **args)


@pytest.mark.parametrize(
    ("summary", "state", "reason"),
    [
        ({}, {}, None),
        ({"numerical": True, "lift": 10_000}, {}, "numerical"),  # checked first
        ({"lift": 24}, {}, "rollover"),  # one side lifted for 0.1 s
        ({"lift": 23}, {}, None),
        ({"roll": math.radians(30.0)}, {}, "rollover"),
        ({"offset_max": 1.9, "offset": 0.0}, {}, "lane_departure"),  # the step's largest
        ({"offset_max": 1.8}, {}, None),
        ({}, {"brake_failed": True}, "brake_failure"),
        ({}, {"speed": 121.0 / 3.6}, "runaway"),
        ({"station": 980.0}, {}, "end"),
        ({"station": 979.0}, {}, None),
        ({"station": 990.0, "lift": 24}, {}, "rollover"),  # a failure before the end
    ],
)
def test_termination_reads_the_steps_maxima_in_order(by_hand, summary, state, reason):
    s = by_hand.summary(by_hand.state(**state), **summary)
    assert termination(_episode(), s) == reason


def test_the_episode_keeps_comfort_safety_and_trip_metrics(by_hand):
    ep = _episode()
    m0 = ep.metrics()
    assert m0["a_v"] == 0.0 and m0["max_brake_temperature"] == -math.inf
    assert m0["mean_downhill_speed"] is None and m0["mean_speed"] == 0.0
    rng = np.random.default_rng(0)
    for k in range(30):
        station = 150.0 + 10.0 * k
        t = np.full(6, 100.0 + k)
        s = by_hand.summary(
            by_hand.state(brake_temperature=t, speed=10.0 + k % 3),
            seat=rng.normal(0.0, 0.5, (24, 3)),
            station=station,
            distance=10.0,
            ltr_axle=np.array([0.1, 0.01 * k, 0.05]),
            sideslip=0.001 * (k % 7),
        )
        ep.add(s)
    m = ep.metrics()
    assert m["time"] == pytest.approx(3.0) and m["distance"] == pytest.approx(300.0)
    assert m["max_ltr_axle"] == (0.1, 0.29, 0.05) and m["max_ltr"] == 0.29
    assert m["max_sideslip"] == pytest.approx(0.006) and m["max_brake_temperature"] == 129.0
    assert m["max_speed"] == 12.0 and m["mean_speed"] == pytest.approx(100.0)
    assert m["mean_downhill_speed"] == pytest.approx(100.0)  # 10 m per 0.1 s on the descent
    # the comfort meter's own values: a_w per axis, a_v, and the running 1 s window
    assert m["a_w"] == ep.comfort.a_w == ep.a_w and m["a_v"] == ep.comfort.a_v == ep.a_v > 0.0
    assert ep.a_w_1s == ep.comfort.a_v_running > 0.0
    assert ep.departure_offset == pytest.approx(episode_params().lane_departure_fraction * 3.75)
    assert not ep.failed
    ep.reason = "runaway"
    assert ep.failed
    ep.reason = "end"
    assert not ep.failed


def test_the_brake_limit_is_passed_once_and_never_in_the_emergency_stops_step(by_hand):
    ep = _episode()
    stop = {"outcome": "stopped", "overrun": 0.0, "sight_distance": 150.0}
    passed, hottest = [], []
    # drums 250, 259.9, 260 (at the limit is not past it), 261, 240 (cooler), 275, then a
    # stop step that heats them to 300, then 290
    for t, s_stop in [
        (250, None),
        (259.9, None),
        (260, None),
        (261, None),
        (240, None),
        (275, None),
        (300, stop),
        (290, None),
    ]:
        ep.add(
            by_hand.summary(
                by_hand.state(brake_temperature=np.full(6, float(t))), emergency_stop=s_stop
            )
        )
        passed.append(ep.brake_limit_passed_now)
        hottest.append(ep.metrics()["max_brake_temperature_drive"])
    assert passed == [False, False, False, True, False, False, False, False]
    assert hottest == [250, 259.9, 260, 261, 261, 275, 275, 290]
    assert ep.metrics()["max_brake_temperature"] == 300.0  # the stop's heat counts there
    # a stop's heat alone never passes the limit
    ep = _episode()
    ep.add(by_hand.summary(by_hand.state(brake_temperature=np.full(6, 200.0))))
    ep.add(by_hand.summary(by_hand.state(brake_temperature=np.full(6, 320.0)), emergency_stop=stop))
    assert not ep.brake_limit_passed_now and ep.metrics()["max_brake_temperature_drive"] == 200.0


def test_a_new_episode_resets_the_comfort_meter():
    meter = ComfortMeter(HZ, running_chunks=10)
    meter.update_chunk(np.ones(5), np.zeros(5), np.linspace(0, 1, 5))
    _episode(comfort=meter)
    assert meter.n_samples == 0 and meter.a_v_running == 0.0

"""Thirty simulated minutes downhill for every vehicle preset: finite throughout, the speed held,
the energy books closed to 1 % (issue 13, "Validation"; figures in docs/vehicle.md).

In a file of its own, apart from the other preset checks (test_presets.py): with pytest-xdist's
``--dist loadfile`` each file runs on one worker, and these runs are the longest of the suite,
so the rest of the preset checks run beside them instead of after them."""

from __future__ import annotations

import numpy as np
import pytest

from truckgym.eval.backend import run_tasks
from truckgym.eval.r13 import DescentCase, descend

#: the presets of test_presets.py
PRESETS = ("rigid_6x4_retarder", "rigid_6x4_exhaust", "tractor_semitrailer_6axle")


# ------------------------------------------------------------------------------ long run
@pytest.fixture(scope="module")
def long_runs():
    """Thirty simulated minutes of every preset, all three side by side (each run is one
    process: about 1.5 min of CPU time; three processes, so that the last does not run alone
    after the others on a 2-core machine)."""
    cases = [
        DescentCase(n, 1.0, 0.04, 50.0, 25_500.0, road_class="B", seed=3, duration_s=1800.0)
        for n in PRESETS
    ]
    return dict(zip(PRESETS, run_tasks(descend, cases, jobs=len(cases)), strict=True))


@pytest.mark.slow
@pytest.mark.parametrize("name", PRESETS)
def test_thirty_minutes_downhill_closes_the_energy_books(long_runs, name, record_property):
    """4 % at 50 km/h for 30 minutes on a class-B road, payload 1 (``eval.r13.descend``): the
    preset's driver (path follower and cruise control at the envs' driver rate) with the gear
    held and the endurance brake first, the service brake as needed. Finite throughout, the
    speed held, and the energy books close: the potential and kinetic energy released equals
    the drums' heat (their ``heat_input``), rolling resistance, the endurance brake (the
    integral of ``retarder_power``: retarder oil, or the exhaust brake's pumping work), the
    engine's motoring drag and gear losses, the clutch's share of the shifts, aerodynamic drag
    and tire slip, up to the suspension dampers' share, the only dissipation the books do not
    hold (positive, within the issue's 1 %: measured 0.41 % on class B; on a smooth plane,
    where the dampers do almost nothing, the books close to -0.01 %: tests/eval/test_r13.py)."""
    out = long_runs[name]
    e = out["energy"]
    record_property(
        "books",
        {
            **e,
            "mean_speed": float(np.mean(out["speeds"][60:])),
            "drum_max": out["drum_max_c"],
            "time": out["time_s"],
            "wall": out["wall_time_s"],
        },
    )
    assert out["finite"] and out["outcome"] == "end"
    assert out["time_s"] == pytest.approx(1800.0, abs=0.01)  # [s] thirty minutes
    assert 0.0 < e["remainder_share"] < 0.01, e  # the 1 %
    assert abs(np.mean(out["speeds"][60:]) - 50.0 / 3.6) < 0.5  # [m/s] cruise held
    assert e["endurance"] > 0.0 and e["engine"] > 0.0  # the endurance brake and engine drag
    assert not out["brake_failed"]

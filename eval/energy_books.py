"""The energy books of a vehicle run: where the potential and kinetic energy a descent gives up
goes (tire slip, rolling resistance, aerodynamic drag, service brakes, endurance brake, engine
drag, suspension), accumulated every physics step; every descent of the cruise rig
(:class:`truckgym.eval.cruise_descent.CruiseRig`) keeps them: ``truckgym r13``,
``truckgym gsrs-compare`` and the 30-minute validation runs (tests/vehicle/test_presets.py)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from truckgym.envs.vehicle import _step

# ----------------------------------------------------------------------------- energy books
_R_FX, _R_FY, _R_FZ = _step.R_FX, _step.R_FY, _step.R_FZ
_R_OMEGA, _R_FRICTION, _R_VX, _R_VY = _step.R_OMEGA, _step.R_FRICTION, _step.R_VX, _step.R_VY


@njit(cache=True)
def _wheel_work(rec, drive, r0, k_wheel, dt, acc):
    """Add one step's wheel work [J] to ``acc``: [0] friction elements (drums + rolling
    resistance), [1] driveline at the wheels (> 0 when it brakes), [2] tire slip (rolling
    radius r0 - F_z / (3 k) with ``k_wheel`` [N/m] the radial stiffness of each wheel
    position)."""
    for i in range(rec.shape[1]):
        om = rec[_R_OMEGA, i]
        acc[0] += abs(rec[_R_FRICTION, i] * om) * dt
        acc[1] -= drive[i] * om * dt
        r_e = r0 - rec[_R_FZ, i] / k_wheel[i] / 3.0
        acc[2] += (rec[_R_FX, i] * (om * r_e - rec[_R_VX, i]) - rec[_R_FY, i] * rec[_R_VY, i]) * dt


class EnergyBooks:
    """Where the energy of a descent goes, accumulated every physics step of a
    :class:`~truckgym.envs.vehicle.vehicle.Vehicle` (``add(state)``).

    Terms the model has [J]: the drums' friction heat (``brakes.heat_input``), rolling
    resistance (the rest of the wheels' friction elements), the driveline's work at the wheels
    (split into the endurance brake, the integral of ``VehicleState.retarder_power``, and the
    engine: motoring drag and gear losses, less throttle work), the clutch (the spin energy
    the wheels lose or gain when the driveline inertia they carry changes: a shift opens the
    clutch and closes it in another gear, the engine speed jumping to the new gear's), the
    aerodynamic drag and tire slip. What they do not hold is the remainder: the suspension
    dampers (> 0) and integration error. Released energy: m g (z0 - z) and the kinetic energy
    of the chassis (m v^2 / 2) and of the spinning wheels with the driveline inertia they
    carry. The vehicle must be driven in gear (``Controls.neutral`` False): in neutral the
    wheels carry no driveline inertia, which the books do not follow.
    """

    def __init__(self, vehicle, gravity: float):
        self.vehicle = vehicle
        self.g = float(gravity)
        self.mass = float(vehicle.config.gross_mass)  # [kg]
        truck = vehicle.truck
        self._r0 = float(truck.r0)
        self._k = np.ascontiguousarray(truck.k_wheel, dtype=np.float64)  # [N/m] per wheel
        self._dt = float(vehicle.dt)
        self._spin = np.asarray(truck.spin_inertia_wheel, dtype=float)  # [kg m^2] per wheel
        driven = [ax.driven for ax in vehicle.config.axles for _ in range(2)]
        self._driven = np.flatnonzero(driven)  # the wheels the driveline's inertia is on
        self._acc = np.zeros(3)
        self.endurance = 0.0  # [J]
        self.aero = 0.0  # [J]
        self.clutch = 0.0  # [J]
        self._j = 0.0  # [kg m^2] driveline inertia on each driven wheel at the last step
        self._start = None
        self._heat0 = 0.0
        self.last = None

    def _kinetic(self, state) -> float:
        """[J] chassis translation, wheel spin and the driveline inertia the wheels carry."""
        omega = state.tires.omega
        w2 = omega * omega
        return (
            0.5 * self.mass * state.speed**2
            + 0.5 * float(np.sum(self._spin * w2))
            + 0.5 * self._j * float(np.sum(w2[self._driven]))
        )

    def open(self, state) -> None:
        """Open the books at ``state`` (the step just taken): its energy is the start."""
        self.vehicle.flush_heat()
        self._j = self.vehicle.driveline.reflected_inertia()
        self._start = (float(state.position[2]), self._kinetic(state))
        self._heat0 = float(np.sum(self.vehicle.brakes.heat_input))
        self._acc[:] = 0.0
        self.endurance = 0.0
        self.aero = 0.0
        self.clutch = 0.0
        self.last = state

    def add(self, state) -> None:
        """Book one physics step (call after every :meth:`Vehicle.step` once opened)."""
        tires = state.tires
        j = self.vehicle.driveline.reflected_inertia()
        if j != self._j:  # the clutch opened or closed: the spin energy of the change
            w = self.last.tires.omega[self._driven]
            self.clutch += 0.5 * (self._j - j) * float(np.sum(w * w))
            self._j = j
        _wheel_work(tires.record, tires.drive_torque, self._r0, self._k, self._dt, self._acc)
        self.endurance += state.retarder_power * self._dt
        self.aero += state.aero_force * state.speed * self._dt
        self.last = state

    def close(self) -> dict:
        """The books [J] from :meth:`open` to the last step added: ``potential``, ``kinetic``
        (released), ``released``, the terms (``service``, ``rolling``, ``endurance``,
        ``engine``, ``clutch``, ``aero``, ``tire_slip``), ``remainder`` (released less the
        terms) and ``remainder_share`` (of the released), ``demand`` (released less aero,
        rolling and tire slip: what the drums and the driveline must take) and the shares of
        it, ``share_service``, ``share_endurance``, ``share_engine`` (engine and clutch) and
        ``share_sum`` (1 less the remainder's share of the demand)."""
        if self._start is None or self.last is None:
            raise ValueError("EnergyBooks: open() the books before close()")
        self.vehicle.flush_heat()
        s = self.last
        z0, ke0 = self._start
        potential = self.mass * self.g * (z0 - float(s.position[2]))
        kinetic = ke0 - self._kinetic(s)
        released = potential + kinetic
        friction, driveline, tire = (float(x) for x in self._acc)
        service = float(np.sum(self.vehicle.brakes.heat_input)) - self._heat0
        rolling = friction - service
        engine = driveline - self.endurance
        books = {
            "service": service,
            "rolling": rolling,
            "endurance": self.endurance,
            "engine": engine,
            "clutch": self.clutch,
            "aero": self.aero,
            "tire_slip": tire,
        }
        remainder = released - sum(books.values())
        demand = released - self.aero - rolling - tire  # what brakes and driveline must take
        out = {
            "potential": potential,
            "kinetic": kinetic,
            "released": released,
            **books,
            "remainder": remainder,
            "remainder_share": remainder / released if released else math.nan,
            "demand": demand,
        }
        # shares of the demand: the drums, the endurance brake, the driveline's own losses
        parts = {"service": service, "endurance": self.endurance, "engine": engine + self.clutch}
        for k, x in parts.items():
            out[f"share_{k}"] = x / demand if demand > 0.0 else math.nan
        out["share_sum"] = out["share_service"] + out["share_endurance"] + out["share_engine"]
        return out


__all__ = ["EnergyBooks"]

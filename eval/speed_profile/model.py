"""The reduced vehicle models the limits use: the hottest drum's heat balance on a descent, the
emergency stop distance, the net lateral acceleration in a curve and the load-transfer ratio per
m/s^2 of it (:class:`Model` holds the vehicle's data)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from truckgym.envs.vehicle.params import G
from truckgym.eval.speed_profile.params import SignParams


@dataclass
class Model:
    """The vehicle data the limits need (reduced models)."""

    config: object
    params: SignParams
    cap: float  # [km/h]
    comfort_limit: float  # [m/s^2]
    adhesion: float  # theta of the carriageway

    def __post_init__(self) -> None:
        from truckgym.assets import load_toml
        from truckgym.envs.emergency import sight_distance
        from truckgym.envs.vehicle.descent import vehicle_driveline
        from truckgym.eval.criteria import default_limits

        c = self.config
        self.mass = float(c.gross_mass)  # [kg]
        torques = np.asarray(c.brake_torques, dtype=float)  # [N m] cold, full pedal
        self.share = float(torques.max() / torques.sum())  # hottest drum's share of the power
        self.torque = float(torques.sum())
        self.radius = float(c.wheel.radius)  # [m]
        self.brakes = c.brakes
        self.lag = float(c.brakes.dead_time + c.brakes.time_constant)  # [s] pneumatic
        mu = float(load_toml("tires/truck_315_80R22.5_lugre.toml")["params"]["mu_sx"]["value"])
        self.a_adhesion = self.params.abs_adhesion_utilisation * mu * self.adhesion * G
        self.driveline = vehicle_driveline(c)
        self.brake_limit = default_limits().brake_temperature  # [C]
        self.ltr_limit = default_limits().ltr
        self.sight = sight_distance()
        jtg = load_toml("roads/jtg_d20.toml")
        e_max = float(
            load_toml("roads/cross_section.toml")["params"]["max_superelevation"]["value"]
        )
        self.jtg_speeds = np.array(jtg["design_speed"]["value"], dtype=float)
        r_lim = np.array(jtg["min_radius_limit"]["value"], dtype=float)
        # JTG's R = V^2 / (127 (mu + e)) at the limit radius with e_max: the side friction
        self.jtg_mu = self.jtg_speeds**2 / (127.0 * r_lim) - e_max
        self.ssf = float(c.static_stability_factor())  # [g]
        self.grid = np.arange(
            self.params.min_sign_speed,
            self.cap + 0.5 * self.params.speed_resolution,
            self.params.speed_resolution,
        )  # [km/h]
        self.retarding = np.array(
            [self.driveline.max_retarding_force(v / 3.6, 1.0)[0] for v in self.grid]
        )  # [N]

    def design_class(self, v_kmh) -> np.ndarray:
        """[km/h] the smallest JTG class at or above each speed (120 above)."""
        speeds = np.sort(self.jtg_speeds)
        k = np.searchsorted(speeds, np.asarray(v_kmh, dtype=float) - 1e-9)
        return speeds[np.minimum(k, len(speeds) - 1)]

    def side_friction(self, v_kmh) -> np.ndarray:
        cls = self.design_class(v_kmh)
        order = {float(v): float(m) for v, m in zip(self.jtg_speeds, self.jtg_mu, strict=True)}
        return np.array([order[float(c)] for c in np.atleast_1d(cls)])

    def brake_power(self, grade) -> np.ndarray:
        """[W] the hottest drum's power at each grid speed on each ``grade`` (dz/ds): (n, v)."""
        from truckgym.envs.vehicle.resistance import MAX_GRADE, steady_descent_brake_power

        v = self.grid / 3.6
        out = np.zeros((len(grade), len(v)))
        for j, g in enumerate(grade):
            d = min(max(-float(g), 0.0), MAX_GRADE)
            if d > 0.0:
                out[j] = steady_descent_brake_power(
                    v, d, self.mass, self.retarding, None, self.config.road_loads
                )
        return out * self.share

    def march(self, stations, grade, t0, speeds_kmh=None) -> np.ndarray:
        """The hottest drum's temperature [C] at each station of a truck driving ``speeds_kmh``
        (per station; default every grid speed, constant) from ``t0`` [C] at the first."""
        from truckgym.envs.vehicle.brakes import thermal_step

        s = np.asarray(stations, dtype=float)
        mid = 0.5 * (np.asarray(grade[:-1]) + np.asarray(grade[1:]))
        ds = np.diff(s)
        if speeds_kmh is None:
            p = self.brake_power(mid)  # (n-1, v)
            v = self.grid / 3.6
            temp = np.full(len(v), float(t0))
            out = np.empty((len(s), len(v)))
            out[0] = temp
            for j in range(len(ds)):
                temp = thermal_step(temp, p[j], v, ds[j] / v, self.brakes)[0]
                out[j + 1] = temp
            return out
        vs = np.maximum(np.asarray(speeds_kmh, dtype=float), 1.0)
        idx = np.clip(np.searchsorted(self.grid, vs), 0, len(self.grid) - 1)
        p = self.brake_power(mid)
        temp = float(t0)
        out = np.empty(len(s))
        out[0] = temp
        for j in range(len(ds)):
            v = vs[j] / 3.6
            temp = float(thermal_step(temp, p[j, idx[j]], v, ds[j] / v, self.brakes)[0])
            out[j + 1] = temp
        return out


def stop_distance(model: Model, v_kmh, temperature, grade) -> np.ndarray:
    """[m] the emergency stop's total distance from ``v_kmh`` with the drums at
    ``temperature`` [C] on ``grade`` (dz/ds): JTG's reaction distance of the design class,
    the pneumatic lag, and the braking at the faded service-brake deceleration (at most the
    ABS's adhesion) less the grade; inf where it cannot decelerate."""
    from truckgym.envs.vehicle.brakes import fade_factor

    v_kmh = np.asarray(v_kmh, dtype=float)
    v = v_kmh / 3.6  # [m/s]
    react = {float(c): model.sight.reaction_time_for(c) for c in model.jtg_speeds}
    t_react = np.vectorize(lambda c: react[float(c)], otypes=[float])(model.design_class(v_kmh))
    fade = np.asarray(fade_factor(np.asarray(temperature, dtype=float), model.brakes))
    a_brake = np.minimum(model.torque * fade / (model.radius * model.mass), model.a_adhesion)
    a = a_brake + G * np.asarray(grade, dtype=float)  # [m/s^2] net; grade < 0 downhill
    brake = v * v / (2.0 * np.maximum(a, 0.05))  # [m]
    return np.where(a > 0.05, v * t_react + v * model.lag + brake, np.inf)


def lateral(prof: dict, v_kmh) -> np.ndarray:
    """[m/s^2] the net lateral acceleration ``v^2 |k| - g e_in`` (e_in the cross slope towards
    the curve's inside) at each station for each speed (stations x speeds)."""
    k = np.abs(prof["curvature"])[:, None]
    e_in = (-np.sign(prof["curvature"]) * prof["cross_slope"])[:, None]
    v = np.asarray(v_kmh, dtype=float)[None, :] / 3.6
    return v * v * k - G * e_in


def ltr_gain(model: Model, traces) -> tuple[float, str]:
    """[1/(m/s^2)] |LTR| per m/s^2 of lateral acceleration: the 90th percentile of the drives'
    samples above ``ltr_fit_min_accel``, else the rigid-body value times the roll
    amplification. Returns it and how it was found."""
    p = model.params
    ratios = []
    for tr in traces:
        ay = np.abs(np.asarray(tr["accel_lat"]))
        keep = ay >= p.ltr_fit_min_accel
        ratios.append(np.abs(np.asarray(tr["ltr"]))[keep] / ay[keep])
    r = np.concatenate(ratios) if ratios else np.zeros(0)
    rigid = p.roll_amplification / (model.ssf * G)
    if r.size >= 20:
        return float(max(np.percentile(r, 90.0), 0.5 / (model.ssf * G))), (
            f"fitted on {r.size} drive samples with |a_y| >= {p.ltr_fit_min_accel:g} m/s^2"
        )
    return rigid, (
        f"rigid-body 1/(g T/2h) x {p.roll_amplification:g} (the drive had only "
        f"{r.size} curve samples)"
    )

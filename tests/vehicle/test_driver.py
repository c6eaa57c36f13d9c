"""Driver models: pure-pursuit steering and the cruise speed controller, checked in closed loop
against stand-in plants defined here (a kinematic bicycle, a point-mass truck), never against
the library's own formulas alone.

Tolerances are stated where they are used, with the reason.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from truckgym.envs.roads import (
    GradeSection,
    Road,
    RoadSpec,
    arc,
    paper_road,
    random_highway,
    straight_grade,
    tangent,
)
from truckgym.envs.vehicle.driver import (
    DriverParams,
    G,
    LongitudinalCommand,
    PathFollower,
    RateLimiter,
    SpeedController,
    blend,
    default_params,
)

# The plant of these tests is kinematic (no understeer unless asked): the geometric pure
# pursuit, without the packaged feed-forward of the real truck's understeer gradient.
P = dataclasses.replace(default_params(), understeer_gradient=0.0)
KMH = 1.0 / 3.6


# ----------------------------------------------------------------------------- test plants
class KinematicBicycle:
    """TEST HELPER (stand-in plant, not library code): kinematic bicycle referenced to the rear
    axle, ``dpsi/ds = tan(delta) / W``. The step is the exact arc for a steering angle held
    over the step (zero-order hold), so the only error is the hold itself.

    Options: ``understeer`` K [rad per m/s^2] makes the realised curvature k solve
    ``delta = atan(W k) + K v^2 k`` (linear understeer gradient); ``ay_max`` [m/s^2] caps
    |v^2 k| (friction / rollover limit); ``lag`` [s] first-order steering-actuator lag and
    ``rate`` a :class:`RateLimiter` before it.
    """

    def __init__(self, x, y, yaw, W, *, understeer=0.0, ay_max=None, lag=0.0, rate=None):
        self.x, self.y, self.yaw, self.W = float(x), float(y), float(yaw), W
        self.K, self.ay_max, self.lag, self.rate = understeer, ay_max, lag, rate
        self.delta = 0.0

    def step(self, cmd: float, v: float, dt: float) -> None:
        if self.rate is not None:
            cmd = self.rate.step(cmd, dt)
        if self.lag > 0.0:
            self.delta += (cmd - self.delta) * (1.0 - math.exp(-dt / self.lag))
        else:
            self.delta = cmd
        k = math.tan(self.delta) / self.W
        if self.K:
            for _ in range(6):  # Newton on atan(W k) + K v^2 k = delta
                f = math.atan(self.W * k) + self.K * v * v * k - self.delta
                k -= f / (self.W / (1.0 + (self.W * k) ** 2) + self.K * v * v)
        if self.ay_max is not None:
            k = max(min(k, self.ay_max / (v * v)), -self.ay_max / (v * v))
        dpsi = v * dt * k
        if abs(k) > 1e-12:
            self.x += (math.sin(self.yaw + dpsi) - math.sin(self.yaw)) / k
            self.y -= (math.cos(self.yaw + dpsi) - math.cos(self.yaw)) / k
        else:
            self.x += v * dt * math.cos(self.yaw)
            self.y += v * dt * math.sin(self.yaw)
        self.yaw += dpsi


def drive(road, v, *, s0=5.0, s1=None, dt=0.01, params=None, **plant):
    """Drive ``road`` at constant speed ``v`` from station s0 to s1 (rear axle in the travel
    lane, aligned with it); returns stations, lateral errors, steering commands."""
    pf = PathFollower(road, P if params is None else params)
    pos, yaw = road.pose(s0)
    car = KinematicBicycle(pos[0], pos[1], yaw, pf.params.wheelbase, **plant)
    s1 = road.length - 50.0 if s1 is None else s1
    out = []
    while True:
        cmd = pf.steer(car.x, car.y, car.yaw, v)
        if pf.station > s1:
            break
        out.append((pf.station, pf.lateral_error, cmd))
        car.step(cmd, v, dt)
    return np.array(out).T


def lookahead(v):
    return min(max(P.lookahead_base + P.lookahead_time * v, P.lookahead_min), P.lookahead_max)


@pytest.fixture(scope="module")
def flat_paper_road():
    return Road.build(paper_road(slope=0.06, road_class=None), np.random.default_rng(0))


def circle_road(radius, turn="left"):
    arc_len = min(math.pi * radius, 900.0)  # <= 180 deg: the road never comes back on itself
    h = (tangent(60.0), arc(radius, length=arc_len, turn=turn))
    spec = RoadSpec(
        horizontal=h,
        vertical=(GradeSection(60.0 + arc_len, 0.0),),
        design_speed=20.0,
        roughness=paper_road(road_class=None).roughness,
    )
    return Road.build(spec, np.random.default_rng(0))


# ----------------------------------------------------------------------------- parameters
def test_asset_loads_with_units_and_sources():
    from truckgym.assets import load_toml
    from truckgym.envs.vehicle.driver_params import DERIVED_FIELDS, DESIGN_FIELDS

    doc = load_toml("vehicle/driver.toml")
    # the design model of the truck (mass, wheelbase, capacities) is the vehicle config's
    assert set(doc["params"]) == {f.name for f in dataclasses.fields(DriverParams)} - {
        *DERIVED_FIELDS,
        *DESIGN_FIELDS,
    }
    for entry in doc["params"].values():
        assert entry["unit"] and entry["source"]
    p = DriverParams.from_asset()
    assert p.wheelbase == pytest.approx(5.48 - 1.40 / 2)  # tandem centre of the KRAZ axles
    assert math.degrees(p.max_steer) == pytest.approx(p.max_steer_angle)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.mass = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"wheelbase": 0.0}, r"DriverParams.wheelbase must be in \(0, 20\]"),
        ({"lookahead_max": 5.0}, "lookahead_max must be >= lookahead_min"),
        ({"max_steer_angle": 90.0}, "max_steer_angle"),
        ({"speed_kp": -0.1}, "speed_kp"),
        ({"mass": float("nan")}, "mass must be finite"),
        ({"retarder_force_max": -1.0}, "retarder_force_max"),
        ({"grade_feedforward": 2.0}, "grade_feedforward"),
    ],
)
def test_params_validation_names_the_field(change, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(P, **change)


# ----------------------------------------------------------------------------- steering
def test_lookahead_grows_with_speed_and_is_clipped(flat_paper_road):
    pf = PathFollower(flat_paper_road, P)
    v = np.linspace(0.0, 60.0, 601)
    L = np.array([pf.lookahead(x) for x in v])
    assert np.all(np.diff(L) >= 0.0)
    assert L[0] == P.lookahead_min and L[-1] == P.lookahead_max
    inside = (P.lookahead_min < L) & (P.lookahead_max > L)
    assert inside.sum() > 100
    assert np.allclose(np.diff(L[inside]), P.lookahead_time * 0.1)  # slope t_la [s]
    assert pf.lookahead(80 * KMH) == pytest.approx(5.0 + 80 / 3.6)  # 27.2 m at 80 km/h
    assert pf.lookahead(-3.0) == P.lookahead_min  # reversing: the forward geometry at v = 0


@pytest.mark.parametrize(
    ("radius", "speed_kmh", "turn"),
    [(100.0, 40.0, "left"), (250.0, 60.0, "right"), (500.0, 80.0, "left")],
)
def test_steady_state_on_a_circle_is_the_kinematic_angle(radius, speed_kmh, turn):
    # pure pursuit from the rear axle is exact on a circle: the commanded arc through the goal
    # point is the lane circle itself once the truck is on it, so delta -> atan(W / R_lane)
    road = circle_road(radius, turn)
    r_lane = radius + 1.875 if turn == "left" else radius - 1.875  # lane 1.875 m right of CL
    s, e, d = drive(road, speed_kmh * KMH)
    late = s > s[-1] - 50.0
    expected = math.atan(P.wheelbase / r_lane) * (1 if turn == "left" else -1)
    # the lane table (cubic Hermite, 1 m samples) is exact to ~1e-9 m and the exact-arc plant
    # adds nothing on a circle: what is left is the decayed transient (measured <= 1e-6 m,
    # delta within 5e-8 relative at R = 100 m); a linear table would ripple by ds^2/(4 L^2)
    assert np.abs(e[late]).max() < 1e-4
    assert d[late] == pytest.approx(expected, rel=1e-5)


def test_paper_s_curve_at_40_to_80_kmh_matches_the_clothoid_cut(flat_paper_road):
    # linearised pure pursuit on a clothoid of sharpness c = dk/ds: the goal-point geometry
    # feeds forward the curvature L/3 ahead, so the rear axle settles c L^3 / 6 inside the
    # curve (damping 1/sqrt(2), ~4 % overshoot); on arcs and tangents it returns to 0.
    c = 1.0 / (500.0 * 100.0)  # R = 500 m, 100 m clothoids (the sharper of the two curves)
    for kmh in (40.0, 60.0, 80.0):
        L = lookahead(kmh * KMH)
        s, e, _ = drive(flat_paper_road, kmh * KMH, s1=1500.0)
        peak = np.abs(e).max()
        assert 0.9 * c * L**3 / 6 < peak < 1.15 * c * L**3 / 6, (kmh, peak)
        assert peak < 0.3  # the stated bound (0.069 m measured at 80 km/h)
        on_arc = (s > 300.0) & (s < 600.0)  # inside the R = 500 m arc (260-643 m)
        assert np.abs(e[on_arc]).min() < 2e-3  # and it converges on the arc


def test_s_curve_with_the_steering_actuator(flat_paper_road):
    # the vehicle's actuator: 25 deg/s rate limit and a 0.3 s lag (a stand-in for steering and
    # tire lag). The lag delays the anticipation and reduces the cut; the loop stays damped.
    s, e, _ = drive(flat_paper_road, 80 * KMH, s1=1500.0, lag=0.3, rate=RateLimiter.for_steering())
    assert np.abs(e).max() < 0.3
    assert np.abs(e[s > 1400.0]).max() < 0.01  # settled on the exit tangent


def test_understeer_offset_and_its_feed_forward(flat_paper_road):
    # an understeering plant (K = 2 deg/g) realises only f = W / (W + K v^2) of the commanded
    # curvature; pure pursuit then runs wide by e = L^2 (1/f - 1) / (2 R) = L^2 K v^2 / (2 R W)
    # (steady state of the goal-point geometry); the feed-forward K v^2 kappa removes it.
    v = 80 * KMH
    K = math.radians(2.0) / G
    L = lookahead(v)
    on_arc = lambda s: (s > 300.0) & (s < 600.0)  # noqa: E731
    s, e, _ = drive(flat_paper_road, v, s1=700.0, understeer=K)
    predicted = -(L**2) * K * v * v / (2 * 500.0 * P.wheelbase)  # outwards: negative, left turn
    assert e[on_arc(s)].mean() == pytest.approx(predicted, rel=0.06)  # measured -0.279 m
    ff = dataclasses.replace(P, understeer_gradient=2.0)
    s, e, _ = drive(flat_paper_road, v, s1=700.0, understeer=K, params=ff)
    assert abs(e[on_arc(s)].mean()) < 0.1 * abs(predicted)
    assert np.abs(e).max() < 0.15


@pytest.mark.parametrize(("design_speed", "seed"), [(40, 0), (40, 2), (60, 0), (80, 2)])
def test_random_highway_stays_in_lane(design_speed, seed):
    # at the design speed: peak |e| bounded by the sharpest clothoid's c L^3 / 6 (+4 %
    # overshoot, +5 mm), and below 0.3 m
    rng = np.random.default_rng(seed)
    road = Road.build(
        random_highway(rng, length=2500, design_speed=design_speed, road_class=None), rng
    )
    c = max(abs(el.k_end - el.k_start) / el.length for el in road.spec.horizontal)
    v = design_speed * KMH
    L = lookahead(v)
    _, e, _ = drive(road, v, dt=0.02)
    assert np.abs(e).max() < min(1.1 * c * L**3 / 6 + 5e-3, 0.3)


def test_it_cannot_save_a_truck_that_is_too_fast(flat_paper_road):
    # geometric only: with lateral acceleration capped at 0.2 g (a slippery road) the same
    # follower keeps the truck in lane at 80 km/h (0.99 m/s^2 needed on R = 500 m) and loses
    # it at 120 km/h (2.22 m/s^2 needed), although it asks for ever more steering
    ay = 0.2 * G
    _, e80, _ = drive(flat_paper_road, 80 * KMH, s1=700.0, ay_max=ay)
    _, e120, _ = drive(flat_paper_road, 120 * KMH, s1=700.0, ay_max=ay)
    assert np.abs(e80).max() < 0.3
    assert np.abs(e120).max() > 3.0  # > half a lane: the truck is off its lane
    assert e120.min() < -3.0  # outwards (left turn: negative offset)


def test_steering_command_respects_its_bounds(flat_paper_road):
    pf = PathFollower(flat_paper_road, P)
    rng = np.random.default_rng(3)
    dmax = P.max_steer
    hits = 0
    for _ in range(400):
        s = rng.uniform(0.0, flat_paper_road.length)
        pos, yaw = flat_paper_road.pose(s, rng.uniform(-8.0, 8.0))
        pf.reset()
        d = pf.steer(pos[0], pos[1], yaw + rng.uniform(-math.pi, math.pi), rng.uniform(0, 35))
        assert -dmax <= d <= dmax
        hits += abs(d) == dmax
    assert hits > 10  # large heading errors at low speed (short L_d) do reach the stops
    # standing, facing 90 deg right of the lane: the goal point (L_min = 10 m) is abeam on the
    # left, kappa = 2 / L_min, atan(W kappa) = 43.7 deg > 35 deg: full left lock
    pos, yaw = flat_paper_road.pose(100.0)
    pf.reset()
    assert pf.steer(pos[0], pos[1], yaw - math.pi / 2, 0.0) == dmax
    assert pf.unclipped_steer == pytest.approx(math.atan(P.wheelbase * 2 / 10.0), rel=1e-3)


def test_station_tracking_survives_a_teleport(flat_paper_road):
    pf = PathFollower(flat_paper_road, P)
    for s in (100.0, 101.0, 900.0, 2500.0, 20.0):  # jumps force the global re-projection
        pos, yaw = flat_paper_road.pose(s, -1.875 + 0.4)
        pf.steer(pos[0], pos[1], yaw, 20.0)
        assert pf.station == pytest.approx(s, abs=2e-3)
        assert pf.lateral_error == pytest.approx(0.4, abs=2e-3)
        assert abs(pf.heading_error) < 1e-3


def test_rate_limiter():
    rl = RateLimiter(0.5, lo=-0.6, hi=0.6)
    out = [rl.step(1.0, 0.1) for _ in range(20)]
    assert np.allclose(np.diff([0.0, *out])[:12], 0.05)  # 0.5 /s * 0.1 s per step
    assert out[-1] == 0.6  # the range bound
    assert rl.step(0.58, 0.1) == pytest.approx(0.58)  # small moves land exactly
    st = RateLimiter.for_steering()
    assert st.max_rate == pytest.approx(math.radians(25.0)) and st.hi == P.max_steer
    st.step(-1.0, 1.0)
    assert st.value == pytest.approx(-math.radians(25.0))
    with pytest.raises(ValueError, match="dt must be in"):
        rl.step(0.0, 0.0)
    with pytest.raises(ValueError, match="max_rate must be in"):
        RateLimiter(0.0)
    with pytest.raises(ValueError, match="target"):
        rl.step(float("nan"), 0.1)


def test_bad_steering_input_names_the_argument(flat_paper_road):
    pf = PathFollower(flat_paper_road, P)
    with pytest.raises(ValueError, match="x must be"):
        pf.steer(float("nan"), 0.0, 0.0, 10.0)
    with pytest.raises(ValueError, match="speed must be"):
        pf.steer(0.0, 0.0, 0.0, math.inf)
    with pytest.raises(ValueError, match="yaw must be"):
        pf.steer(0.0, 0.0, "north", 10.0)
    with pytest.raises(ValueError, match="road must be"):
        PathFollower(object())
    with pytest.raises(ValueError, match="offset must be"):
        PathFollower(flat_paper_road, offset=80.0)


def test_steering_is_deterministic(flat_paper_road):
    a = drive(flat_paper_road, 70 * KMH, s1=800.0, lag=0.2)
    b = drive(flat_paper_road, 70 * KMH, s1=800.0, lag=0.2)
    assert np.array_equal(a, b)


# ----------------------------------------------------------------------------- speed
class PointMassTruck:
    """TEST HELPER (stand-in plant): m dv/dt = F_drive - F_ret - F_brake - rolling - air -
    m g sin(theta), every actuator behind a first-order lag (engine 0.3 s, retarder fill
    1.0 s, air brakes 0.4 s). F_drive = throttle min(60 kN, 250 kW / v); rolling resistance
    0.007 m g cos(theta); air 0.5 rho CdA v^2 with rho = 1.2 kg/m^3, CdA = 6 m^2."""

    def __init__(self, m=25000.0, f_ret=17e3, f_brk=125e3, p_drive=250e3, v=0.0):
        self.m, self.f_ret, self.f_brk, self.p_drive = m, f_ret, f_brk, p_drive
        self.v = v
        self.act = [0.0, 0.0, 0.0]

    def force_at(self, thr, ret, brk, v):
        return thr * min(60e3, self.p_drive / max(v, 1.0)) - ret * self.f_ret - brk * self.f_brk

    def step(self, cmd: LongitudinalCommand, grade: float, dt: float) -> float:
        for i, (u, tau) in enumerate(
            zip((cmd.throttle, cmd.retarder, cmd.brake), (0.3, 1.0, 0.4), strict=True)
        ):
            self.act[i] += (u - self.act[i]) * (1.0 - math.exp(-dt / tau))
        th = math.atan(grade)
        f = self.force_at(*self.act, self.v)
        f -= 0.007 * self.m * G * math.cos(th) + 0.5 * 1.2 * 6.0 * self.v**2
        f -= self.m * G * math.sin(th)
        self.v += f / self.m * dt
        return self.v


def cruise(truck, sc, target, grade, T, dt=0.02, **kw):
    """Run ``T`` s; ``target`` and ``grade`` are numbers or functions of (t, x)."""
    x, rows = 0.0, []
    for k in range(round(T / dt)):
        t = k * dt
        vt = target(t, x) if callable(target) else target
        g = grade(t, x) if callable(grade) else grade
        c = sc.control(vt, truck.v, dt, g, **kw)
        rows.append((t, truck.v, c.throttle, c.retarder, c.brake, x))
        x += truck.step(c, g, dt) * dt
    return np.array(rows).T


def settled(v0, **plant):
    truck = PointMassTruck(v=v0, **plant)
    sc = SpeedController()
    cruise(truck, sc, v0, 0.0, 150.0)  # reach the steady state first
    return truck, sc


def full_throttle_time(v0, v1, dt=0.02):
    truck = PointMassTruck(v=v0)
    t = 0.0
    while truck.v < v1:
        truck.step(LongitudinalCommand(1.0, 0.0, 0.0, 1.0), 0.0, dt)
        t += dt
    return t


def test_blend_retarder_first_then_brake():
    r = 17.0 / 142.0
    u = np.linspace(-1.0, 1.0, 2001)
    cmds = [blend(x, r) for x in u]
    thr = np.array([c.throttle for c in cmds])
    ret = np.array([c.retarder for c in cmds])
    brk = np.array([c.brake for c in cmds])
    assert np.all((thr == 0) | ((ret == 0) & (brk == 0)))  # never drive and brake together
    assert np.all(ret[brk > 0] == 1.0)  # the pedal only once the retarder is saturated
    # the retarding force is linear in the demand (continuous at -r)
    force = ret * 17.0 + brk * 125.0
    neg = u < 0
    assert np.allclose(force[neg], -u[neg] * 142.0)
    assert blend(-1.0, r).brake == 1.0 and blend(1.0, r).throttle == 1.0
    assert blend(-0.5, 0.0) == LongitudinalCommand(0.0, 0.0, 0.5, -0.5)  # no retarder
    with pytest.raises(ValueError, match="demand must be in"):
        blend(1.5, r)


@pytest.mark.parametrize(("v0", "v1"), [(60.0, 61.0), (60.0, 80.0), (40.0, 80.0)])
def test_speed_up_time_and_overshoot(v0, v1):
    # target steps: the reference ramps at <= 0.5 m/s^2 (or what the drive force allows), so
    # the truck arrives within 0.5 km/h no later than 1.15 x the full-throttle time + 3 s
    # (ramp start, the 0.3 s engine lag), and overshoots by < 0.3 km/h (measured <= 0.07;
    # arrival 14.2 s vs 14.3 s full throttle for 60->80, 25.0 vs 23.2 s for 40->80)
    truck, sc = settled(v0 * KMH)
    t, v, _, _, brk, _ = cruise(truck, sc, v1 * KMH, 0.0, 120.0)
    arrive = t[np.nonzero(np.abs(v - v1 * KMH) > 0.5 * KMH)[0][-1] + 1]
    t_min = max(full_throttle_time(v0 * KMH, (v1 - 0.5) * KMH), (v1 - v0 - 0.5) * KMH / 0.5)
    assert arrive < 1.15 * t_min + 3.0, (arrive, t_min)
    assert (v.max() - v1 * KMH) < 0.3 * KMH
    assert abs(v[-1] - v1 * KMH) < 0.01 * KMH
    assert brk.max() == 0.0


def test_slowing_down_uses_the_retarder(flat_paper_road):
    truck, sc = settled(80 * KMH)
    t, v, _, ret, brk, _ = cruise(truck, sc, 60 * KMH, 0.0, 90.0)
    # 0.5 m/s^2 is inside the retarder's 0.68 m/s^2: no service brake
    assert brk.max() == 0.0 and ret.max() > 0.5
    assert 60 * KMH - v.min() < 1.5 * KMH  # undershoot, from the 1 s retarder fill lag
    assert t[np.nonzero(np.abs(v - 60 * KMH) > 0.5 * KMH)[0][-1] + 1] < 20.0 / 3.6 / 0.5 + 8


def _downhill(slope, **plant_and_kw):
    """Cruise at 60 km/h for 160 s down a straight_grade road (vertical curves included): the
    grade starts at 300 m (t = 18 s) and the truck is still on it at the end (2670 m)."""
    road = Road.build(
        straight_grade(length=2500.0, slope=slope, road_class=None, lead_in=300),
        np.random.default_rng(0),
    )
    kw = {k: plant_and_kw.pop(k) for k in list(plant_and_kw) if k.endswith("capacity")}
    truck, sc = settled(60 * KMH, **plant_and_kw)
    return cruise(truck, sc, 60 * KMH, lambda t, x: float(road.grade(x)), 160.0, **kw)


def test_holds_speed_downhill_with_retarder_then_brake():
    # 4 %: the retarder alone (needs ~7 kN of its 17 kN); the service brake stays off
    t, v, thr, ret, brk, _ = _downhill(0.04)
    assert brk.max() == 0.0 and 0.2 < ret[-1] < 0.9
    assert np.abs(v - 60 * KMH).max() < 1.0 * KMH  # measured 0.26 km/h
    # 6 % with an 8 kN endurance brake (exhaust brake only) that the env reports: the
    # retarder saturates and the pedal supplies the rest (~4 kN, 3 % pedal)
    t, v, thr, ret, brk, _ = _downhill(0.06, f_ret=8e3, retarder_capacity=8e3)
    late = t > 120.0
    assert np.all(ret[late] == 1.0) and np.all(brk[late] > 0.01) and thr[late].max() == 0.0
    assert np.all(ret[brk > 0] == 1.0)
    m = 25000.0
    need = m * G * (0.06 / math.hypot(1, 0.06) - 0.007) - 0.5 * 1.2 * 6 * (60 * KMH) ** 2
    assert brk[-1] * 125e3 == pytest.approx(need - 8e3, rel=0.02)  # force balance of the plant
    assert np.abs(v - 60 * KMH).max() < 1.0 * KMH
    assert np.abs(v[late] - 60 * KMH).max() < 0.01 * KMH
    # the same truck, but the driver believes the nominal 17 kN: the integrator makes up for
    # the missing 9 kN with the pedal, a little later
    t, v, *_ = _downhill(0.06, f_ret=8e3)
    assert np.abs(v[t > 120.0] - 60 * KMH).max() < 0.01 * KMH
    assert np.abs(v - 60 * KMH).max() < 3.0 * KMH


def test_gravity_feed_forward_helps_on_the_grade():
    with_ff = _downhill(0.06)[1]
    sc_params = dataclasses.replace(P, grade_feedforward=0.0)
    road = Road.build(
        straight_grade(length=2500.0, slope=0.06, road_class=None, lead_in=300),
        np.random.default_rng(0),
    )
    truck = PointMassTruck(v=60 * KMH)
    sc = SpeedController(sc_params)
    cruise(truck, sc, 60 * KMH, 0.0, 150.0)
    no_ff = cruise(truck, sc, 60 * KMH, lambda t, x: float(road.grade(x)), 160.0)[1]
    dev_ff, dev_no = np.abs(with_ff - 60 * KMH).max(), np.abs(no_ff - 60 * KMH).max()
    assert dev_ff < 0.5 * dev_no, (dev_ff, dev_no)


class NaivePI:
    """TEST HELPER: the same PI (same gains, same blending) without anti-windup or reference
    ramp - the controller the anti-windup test must beat."""

    def __init__(self):
        self.i = 0.0

    def control(self, vt, v, dt, grade):
        e = vt - v
        self.i += P.speed_ki * e * dt
        f = P.mass * (P.speed_kp * e + self.i) + P.mass * G * grade / math.hypot(1, grade)
        hi, lo = min(60e3, 250e3 / max(v, 1.0)), -(17e3 + 125e3)
        f = min(max(f, lo), hi)
        return blend(f / hi if f >= 0 else f / -lo, 17.0 / 142.0)


def test_no_windup_after_a_long_saturation():
    # 90 s up a 5 % grade at full throttle (the truck cannot hold 80 km/h), then level
    def grade(t, x):
        return 0.05 if 10.0 < t < 100.0 else 0.0

    truck, sc = settled(80 * KMH)
    t, v, thr, *_ = cruise(truck, sc, 80 * KMH, grade, 250.0)
    assert thr[(t > 20) & (t < 100)].min() == 1.0 and v[t < 100].min() < 65 * KMH
    ours = v.max() - 80 * KMH
    assert ours < 0.5 * KMH  # measured 0.28 km/h (the P/I approach behind the 0.3 s lag)
    truck = PointMassTruck(v=80 * KMH)
    naive = NaivePI()
    cruise(truck, naive, 80 * KMH, 0.0, 150.0)
    naive_over = cruise(truck, naive, 80 * KMH, grade, 250.0)[1].max() - 80 * KMH
    assert naive_over > 3.0 * KMH  # the check discriminates: the naive PI overshoots 34 km/h
    assert sc.integral < (60e3 - 0) / P.mass


@pytest.mark.parametrize("mass", [18000.0, 32000.0])
def test_mass_mismatch_still_converges(mass):
    # the driver's design model says 25 t; a lighter/heavier truck scales the loop gain and
    # the ramp feed-forward by 25/m: still stable; the light truck runs ahead of the ramp and
    # overshoots more (measured 1.17 km/h at 18 t, 0.21 at 25 t, 0.03 at 32 t)
    truck = PointMassTruck(m=mass, v=60 * KMH)
    sc = SpeedController()
    cruise(truck, sc, 60 * KMH, 0.0, 150.0)
    t, v, *_ = cruise(truck, sc, 70 * KMH, 0.0, 150.0)
    assert v.max() - 70 * KMH < 1.5 * KMH
    assert np.abs(v[t > 40] - 70 * KMH).max() < 0.1 * KMH


def test_bad_speed_input_names_the_argument():
    sc = SpeedController()
    for kwargs, name in (
        ({"dt": 0.0}, "dt"),
        ({"target_speed": -1.0}, "target_speed"),
        ({"speed": float("nan")}, "speed"),
        ({"grade": 1.5}, "grade"),
        ({"retarder_capacity": -5.0}, "retarder_capacity"),
        ({"drive_capacity": 0.0}, "drive_capacity"),
    ):
        args = {"target_speed": 20.0, "speed": 20.0, "dt": 0.01} | kwargs
        with pytest.raises(ValueError, match=f"{name} must be"):
            sc.control(**args)


def test_speed_control_is_deterministic_and_bounded():
    runs = []
    for _ in range(2):
        truck, sc = settled(50 * KMH)
        runs.append(
            cruise(
                truck,
                sc,
                lambda t, x: (50 + 20 * math.sin(t / 15)) * KMH,
                lambda t, x: 0.05 * math.sin(t / 40),
                200.0,
            )
        )
    assert np.array_equal(runs[0], runs[1])
    pedals = runs[0][2:5]
    assert pedals.min() >= 0.0 and pedals.max() <= 1.0

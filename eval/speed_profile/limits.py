"""The limit of every criterion per station (the largest grid speed below which every grid speed
passes), and the signs settled on the drum temperatures of a truck driving them."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from truckgym.envs.vehicle.params import G
from truckgym.eval.speed_profile.drives import on_grid
from truckgym.eval.speed_profile.model import Model, lateral, stop_distance
from truckgym.eval.speed_profile.signs import Segment, advise, min_segments, per_station


def _largest_ok(grid, ok) -> np.ndarray:
    """Per row of ``ok`` (stations x grid speeds), the largest grid speed below which every
    grid speed passes; 0 where even the first fails."""
    bad = ~ok
    first = np.where(bad.any(axis=1), bad.argmax(axis=1), ok.shape[1])
    out = np.where(first > 0, grid[np.maximum(first - 1, 0)], 0.0)
    return np.where(first >= ok.shape[1], np.inf, out)


def brake_limit(model: Model, prof: dict, temperature) -> np.ndarray:
    """[km/h] per station: the fastest grid speed at which the rest of the road, driven at that
    constant speed from the drum ``temperature`` [C] there, keeps the hottest drum below the
    brake limit (inf: every grid speed does)."""
    from truckgym.envs.vehicle.brakes import thermal_step

    s, grade = prof["station"], prof["grade"]
    mid = 0.5 * (grade[:-1] + grade[1:])
    p = model.brake_power(mid)  # (n-1, v)
    v = model.grid / 3.6
    t0 = np.asarray(temperature, dtype=float)
    temp = np.repeat(t0[:, None], len(v), axis=1)  # (starts, v)
    hottest = temp.copy()
    ds = np.diff(s)
    heated = np.flatnonzero(np.any(p > 0.0, axis=1))
    last = int(heated[-1]) if heated.size else -1  # past it the drums only cool
    for j in range(last + 1):
        # starts at or before station j march on; the later ones wait at their own t0
        act = slice(0, j + 1)
        temp[act] = thermal_step(
            temp[act], p[j][None, :], v[None, :], (ds[j] / v)[None, :], model.brakes
        )[0]
        np.maximum(hottest[act], temp[act], out=hottest[act])
    return _largest_ok(model.grid, hottest < model.brake_limit)


def stop_limit(model: Model, prof: dict, temperature) -> tuple[np.ndarray, np.ndarray]:
    """[km/h] per station the fastest grid speed whose modelled stop stays within JTG's sight
    distance (inf: every one), and [m] the margin at the station's own limit speed grid."""
    g = ahead_mean(prof["station"], prof["grade"], 100.0)
    vv = model.grid[None, :]
    cls = model.design_class(model.grid)
    sight = np.array([[model.sight.distance(c, float(gi)) for c in cls] for gi in g])
    dist = stop_distance(
        model,
        np.broadcast_to(vv, sight.shape),
        np.asarray(temperature, dtype=float)[:, None],
        g[:, None],
    )
    ok = dist <= sight
    return _largest_ok(model.grid, ok), sight - dist


def ahead_mean(s, values, window: float) -> np.ndarray:
    """The mean of ``values`` over the next ``window`` [m] at each station."""
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(s))))
    end = np.minimum(s + window, s[-1])
    c_end = np.interp(end, s, cum)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = (c_end - cum) / (end - s)
    return np.where(end - s > 1e-9, out, values)


def station_limits(model: Model, prof: dict, trace: dict, temperature, gain: float) -> dict:
    """Every criterion's limit [km/h] per station, from ``trace`` (a drive, for its seat a_w
    and speed) and the drum ``temperature`` [C] per station."""
    p = model.params
    s = prof["station"]
    grid = model.grid
    out = {"brake": brake_limit(model, prof, temperature)}
    out["stop"], _ = stop_limit(model, prof, temperature)
    a_net = lateral(prof, grid)  # (n, v)
    out["curve"] = _largest_ok(grid, a_net <= model.side_friction(grid)[None, :] * G + 1e-12)
    out["stability"] = _largest_ok(grid, gain * a_net <= p.ltr_design)
    v_drive = np.maximum(on_grid(trace, "speed", s), 0.0)  # [m/s]
    aw = on_grid(trace, "a_w_1s", s)
    aw = np.sqrt(np.maximum(_window_mean(s, aw * aw, p.comfort_window), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(
            v_drive[:, None] > 1.0,
            (grid[None, :] / 3.6 / np.maximum(v_drive[:, None], 1.0)) ** p.comfort_exponent,
            0.0,
        )
    out["comfort"] = _largest_ok(grid, aw[:, None] * scale < model.comfort_limit)
    return out


def _window_mean(s, values, window: float) -> np.ndarray:
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(s))))
    a = np.maximum(s - 0.5 * window, s[0])
    b = np.minimum(s + 0.5 * window, s[-1])
    with np.errstate(invalid="ignore", divide="ignore"):
        out = (np.interp(b, s, cum) - np.interp(a, s, cum)) / (b - a)
    return np.where(b - a > 1e-9, out, values)


class Settled(NamedTuple):
    """The signs settled on the drum temperatures of a truck driving them."""

    drive_temperature: np.ndarray  # [C] the drive's hottest drum per station
    temperature: np.ndarray  # [C] the drum state the limits were derived from
    sign_temperature: np.ndarray  # [C] the reduced model's, at the signed speeds
    limits: dict  # criterion -> [km/h] per station
    advice: dict  # advise()'s result for those limits
    segments: list[Segment]


def settle_signs(model: Model, prof: dict, trace: dict, gain: float) -> Settled:
    """Limits and signs from the drive ``trace``; then the drum temperatures of a truck at the
    signed speeds (the reduced model) replace the drive's where hotter, and the limits are
    derived again until the drum state no longer changes (at most 10 times); each new set of
    segments is no faster than the one before."""
    s = prof["station"]
    temp_drive = on_grid(trace, "brake_temperature", s)
    temp = temp_drive.copy()
    limits = station_limits(model, prof, trace, temp, gain)
    adv = advise(model, prof, limits)
    segments = adv["segments"]
    t_sign = temp_drive
    for _ in range(10):
        sign_v, _ = per_station(segments, s)
        t_sign = model.march(s, prof["grade"], temp_drive[0], sign_v)
        new_temp = np.maximum(temp_drive, t_sign)
        if np.allclose(new_temp, temp, atol=0.5):
            break
        temp = new_temp
        limits = station_limits(model, prof, trace, temp, gain)
        adv = advise(model, prof, limits)
        segments = min_segments(segments, adv["segments"])
    return Settled(temp_drive, temp, t_sign, limits, adv, segments)

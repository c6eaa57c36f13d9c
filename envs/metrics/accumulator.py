"""The online form of the safety metrics: :class:`SafetyAccumulator` (one physics step, a chunk,
or a chunk its caller has already reduced at a time); :func:`~truckgym.envs.metrics.safety.
summarize` runs it over a whole record."""

from __future__ import annotations

import math

import numpy as np

from truckgym.envs.metrics.dynamics import WHEELS, axle_load_transfer, vehicle_load_transfer
from truckgym.envs.metrics.safety_results import (
    BrakeTemperatureStats,
    SafetySummary,
    TireForceStats,
    safety_params,
)
from truckgym.envs.validation import finite_array, scalar_in_range

__all__ = ["SafetyAccumulator"]

# ----------------------------------------------------------------------------------------------
# Run summary (batch) and accumulator (online): one set of running sums serves both
# ----------------------------------------------------------------------------------------------

_WHEEL_CHANNELS = ("fx", "fy", "fz", "mz", "slip", "slip_angle")
#: the wheel channels whose r.m.s. is kept: the four tire loads and the slip angle
_SQUARED = [0, 1, 2, 3, 5]


class SafetyAccumulator:
    """Online safety statistics: call :meth:`update` once per physics step of length ``dt`` [s].

    Per-wheel inputs have one value per wheel (``n_wheels``, default 6 in :data:`WHEELS` order);
    ``lateral_offset``, ``brake_temperature`` and ``wheel_roll`` (each wheel's roll angle: the
    inclination of its spin axis to the horizontal [rad]) are recorded only if enabled.
    :meth:`summary` equals :func:`summarize` on the stacked inputs (to rounding: sums of
    squares are added sample by sample; they are sums of non-negative terms, so no cancellation
    occurs and the relative error stays below n * 1.1e-16).
    """

    def __init__(
        self,
        dt,
        *,
        n_wheels: int = len(WHEELS),
        track_lateral_offset: bool = True,
        n_brakes: int = len(WHEELS),
        brake_temperature_limit: float | None = None,
        track_wheel_roll: bool = False,
    ) -> None:
        self.dt = scalar_in_range("dt", dt, 0.0, lo_open=True)
        if not (isinstance(n_wheels, int) and n_wheels >= 2 and n_wheels % 2 == 0):
            raise ValueError(f"n_wheels must be an even integer >= 2, got {n_wheels!r}")
        if not (isinstance(n_brakes, int) and n_brakes >= 0):
            raise ValueError(f"n_brakes must be an integer >= 0 (0: not tracked), got {n_brakes!r}")
        if brake_temperature_limit is None:
            brake_temperature_limit = safety_params().brake_temperature_limit
        self.brake_temperature_limit = scalar_in_range(
            "brake_temperature_limit", brake_temperature_limit
        )
        self.n_wheels = n_wheels
        self.n_brakes = n_brakes
        self.track_lateral_offset = bool(track_lateral_offset)
        self.track_wheel_roll = bool(track_wheel_roll)
        self.reset()

    def reset(self) -> None:
        nw, nb = self.n_wheels, self.n_brakes
        self.n = 0  # samples added
        self._n_full = 0  # of them, samples with every channel (not reduced by the caller)
        self._sum2 = np.zeros((len(_SQUARED), nw))  # fx, fy, fz, mz, slip angle
        self._maxabs = np.zeros((len(_WHEEL_CHANNELS), nw))
        self._min_fz = np.full(nw, np.inf)
        self._max_ltr_axle = np.zeros(nw // 2)
        self._max_ltr = 0.0
        self._n_lift = 0
        self._max_roll = self._max_beta = self._max_ay = self._max_r = 0.0
        self._sum2_ay = self._sum2_roll = self._sum2_beta = 0.0
        self._max_wroll = np.zeros(nw)
        self._sum2_wroll = np.zeros(nw)
        self._max_off = 0.0
        self._sum2_off = 0.0
        self._t_max = np.full(nb, -np.inf)
        self._t_sum = np.zeros(nb)
        self._t_final = np.zeros(nb)
        self._n_above = np.zeros(nb, dtype=np.int64)
        self._n_any_above = 0

    def update(
        self,
        *,
        fx,
        fy,
        fz,
        mz,
        slip,
        slip_angle,
        roll: float,
        sideslip: float,
        lateral_acceleration: float,
        yaw_rate: float,
        lateral_offset: float | None = None,
        brake_temperature=None,
        wheel_roll=None,
    ) -> None:
        """Add one step: per-wheel tire forces [N], aligning torques [N m], longitudinal slip
        [-] and slip angles [rad]; body roll and sideslip [rad], lateral acceleration [m/s^2],
        yaw rate [rad/s]; lateral offset [m]; brake temperatures [degC]; wheel roll [rad]."""
        try:
            wheel = np.array([fx, fy, fz, mz, slip, slip_angle], dtype=float)
            body = (float(roll), float(sideslip), float(lateral_acceleration), float(yaw_rate))
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"fx, fy, fz, mz, slip, slip_angle must each hold {self.n_wheels} numbers and "
                "roll, sideslip, lateral_acceleration, yaw_rate must be numbers"
            ) from exc
        if (
            wheel.shape != (len(_WHEEL_CHANNELS), self.n_wheels)
            or not np.isfinite(wheel).all()
            or not all(map(math.isfinite, body))
            or (self.track_lateral_offset != (lateral_offset is not None))
            or ((self.n_brakes > 0) != (brake_temperature is not None))
            or (self.track_wheel_roll != (wheel_roll is not None))
        ):
            # Slow path: let the chunk validation name the offending argument.
            self._add(
                wheel[:, None, :] if wheel.ndim == 2 else wheel,
                np.asarray([body]),
                None if lateral_offset is None else np.asarray([lateral_offset], dtype=float),
                None if brake_temperature is None else np.asarray([brake_temperature], float),
                None if wheel_roll is None else np.asarray([wheel_roll], dtype=float),
            )
            raise AssertionError(
                "unreachable: _add must have rejected the sample"
            )  # pragma: no cover
        fzl = wheel[2].tolist()
        if min(fzl) < 0.0:
            raise ValueError(f"fz must be >= 0 (normal load, N), got {fzl!r}")
        off = bt = wr = None
        if wheel_roll is not None:
            wr = finite_array("wheel_roll", wheel_roll)
            if wr.shape != (self.n_wheels,):
                raise ValueError(
                    f"wheel_roll must hold {self.n_wheels} values, got shape {wr.shape}"
                )
        if lateral_offset is not None:
            off = scalar_in_range("lateral_offset", lateral_offset)
        if brake_temperature is not None:
            bt = finite_array("brake_temperature", brake_temperature)
            if bt.shape != (self.n_brakes,):
                raise ValueError(
                    f"brake_temperature must hold {self.n_brakes} values, got shape {bt.shape}"
                )
        # Validated: the same statistics as _add, in operations that cost microseconds.
        self.n += 1
        self._n_full += 1
        f = wheel[_SQUARED]
        self._sum2 += f * f
        np.maximum(self._maxabs, np.abs(wheel), out=self._maxabs)
        np.minimum(self._min_fz, wheel[2], out=self._min_fz)
        left, right = fzl[0::2], fzl[1::2]
        ltr = self._max_ltr_axle
        for i, (fl, fr) in enumerate(zip(left, right, strict=True)):
            tot = fl + fr
            if tot > 0.0:
                a = abs(fr - fl) / tot
                if a > ltr[i]:
                    ltr[i] = a
        sl, sr = sum(left), sum(right)
        if sl + sr > 0.0:
            self._max_ltr = max(self._max_ltr, abs(sr - sl) / (sl + sr))
        if min(fzl) <= 0.0:
            self._n_lift += 1
        roll_, beta, ay, r = body
        self._max_roll = max(self._max_roll, abs(roll_))
        self._max_beta = max(self._max_beta, abs(beta))
        self._max_ay = max(self._max_ay, abs(ay))
        self._max_r = max(self._max_r, abs(r))
        self._sum2_ay += ay * ay
        self._sum2_roll += roll_ * roll_
        self._sum2_beta += beta * beta
        if wr is not None:
            np.maximum(self._max_wroll, np.abs(wr), out=self._max_wroll)
            self._sum2_wroll += wr * wr
        if off is not None:
            self._max_off = max(self._max_off, abs(off))
            self._sum2_off += off * off
        if bt is not None:
            np.maximum(self._t_max, bt, out=self._t_max)
            self._t_sum += bt
            self._t_final = bt.copy()
            above = bt > self.brake_temperature_limit
            self._n_above += above
            if above.any():
                self._n_any_above += 1

    def update_chunk(
        self,
        *,
        fx,
        fy,
        fz,
        mz,
        slip,
        slip_angle,
        roll,
        sideslip,
        lateral_acceleration,
        yaw_rate,
        lateral_offset=None,
        brake_temperature=None,
        wheel_roll=None,
    ) -> None:
        """Add several steps: per-wheel arrays of shape (n, n_wheels) (``wheel_roll`` too),
        scalars of shape (n,), brake temperatures (n, n_brakes)."""
        wheel = [np.asarray(v, dtype=float) for v in (fx, fy, fz, mz, slip, slip_angle)]
        shapes = {v.shape for v in wheel}
        if len(shapes) != 1 or wheel[0].ndim != 2:
            raise ValueError(
                "fx, fy, fz, mz, slip, slip_angle must be arrays of the same shape "
                f"(n, n_wheels), got {[v.shape for v in wheel]}"
            )
        body = [
            np.asarray(v, dtype=float) for v in (roll, sideslip, lateral_acceleration, yaw_rate)
        ]
        self._add(
            np.stack(wheel),
            np.stack(body, axis=-1) if len({b.shape for b in body}) == 1 else _bad_body(body),
            None if lateral_offset is None else np.asarray(lateral_offset, dtype=float),
            None if brake_temperature is None else np.asarray(brake_temperature, dtype=float),
            None if wheel_roll is None else np.asarray(wheel_roll, dtype=float),
        )

    def _add(self, wheel, body, offset, brakes, wroll) -> None:
        # wheel: (6, n, n_wheels); body: (n, 4); offset: (n,); brakes: (n, n_brakes);
        # wroll: (n, n_wheels)
        n = wheel.shape[1]
        if wheel.shape[2] != self.n_wheels:
            raise ValueError(
                f"per-wheel inputs must have {self.n_wheels} values, got {wheel.shape[2]}"
            )
        if body.shape != (n, 4):
            raise ValueError(
                f"roll, sideslip, lateral_acceleration, yaw_rate must have {n} "
                f"samples, got shape {body.shape}"
            )
        for i, name in enumerate(_WHEEL_CHANNELS):
            if not np.all(np.isfinite(wheel[i])):
                raise ValueError(f"{name} must be finite (no NaN or inf), got {wheel[i]!r}")
        for i, name in enumerate(("roll", "sideslip", "lateral_acceleration", "yaw_rate")):
            if not np.all(np.isfinite(body[:, i])):
                raise ValueError(f"{name} must be finite (no NaN or inf), got {body[:, i]!r}")
        fz = wheel[2]
        if np.any(fz < 0.0):
            raise ValueError(f"fz must be >= 0 (normal load, N), got min {fz.min()!r}")
        if self.track_lateral_offset != (offset is not None):
            raise ValueError(
                "lateral_offset must be given at every step when track_lateral_offset=True "
                "and never otherwise"
            )
        if (self.n_brakes > 0) != (brakes is not None):
            raise ValueError(
                f"brake_temperature must be given at every step when n_brakes={self.n_brakes} > 0"
                " and never otherwise"
            )
        if self.track_wheel_roll != (wroll is not None):
            raise ValueError(
                "wheel_roll must be given at every step when track_wheel_roll=True "
                "and never otherwise"
            )
        if wroll is not None:
            wroll = finite_array("wheel_roll", wroll)
            if wroll.shape != (n, self.n_wheels):
                raise ValueError(
                    f"wheel_roll must have shape ({n}, {self.n_wheels}), got {wroll.shape}"
                )
        if offset is not None:
            offset = finite_array("lateral_offset", offset)
            if offset.shape != (n,):
                raise ValueError(f"lateral_offset must have {n} samples, got {offset.shape}")
        if brakes is not None:
            brakes = finite_array("brake_temperature", brakes)
            if brakes.shape != (n, self.n_brakes):
                raise ValueError(
                    f"brake_temperature must have shape ({n}, {self.n_brakes}), got {brakes.shape}"
                )
        if n == 0:
            return
        self.n += n
        self._n_full += n
        sq = wheel[_SQUARED]
        self._sum2 += np.einsum("cnw,cnw->cw", sq, sq)
        np.maximum(self._maxabs, np.abs(wheel).max(axis=1), out=self._maxabs)
        np.minimum(self._min_fz, fz.min(axis=0), out=self._min_fz)
        ltr = np.abs(axle_load_transfer(fz))
        np.maximum(self._max_ltr_axle, ltr.max(axis=0), out=self._max_ltr_axle)
        self._max_ltr = max(self._max_ltr, float(np.abs(vehicle_load_transfer(fz)).max()))
        self._n_lift += int(np.count_nonzero(np.any(fz <= 0.0, axis=1)))
        ab = np.abs(body).max(axis=0)
        self._max_roll = max(self._max_roll, float(ab[0]))
        self._max_beta = max(self._max_beta, float(ab[1]))
        self._max_ay = max(self._max_ay, float(ab[2]))
        self._max_r = max(self._max_r, float(ab[3]))
        self._sum2_ay += float(np.dot(body[:, 2], body[:, 2]))
        self._sum2_roll += float(np.dot(body[:, 0], body[:, 0]))
        self._sum2_beta += float(np.dot(body[:, 1], body[:, 1]))
        if wroll is not None:
            np.maximum(self._max_wroll, np.abs(wroll).max(axis=0), out=self._max_wroll)
            self._sum2_wroll += np.einsum("nw,nw->w", wroll, wroll)
        if offset is not None:
            self._max_off = max(self._max_off, float(np.abs(offset).max()))
            self._sum2_off += float(np.dot(offset, offset))
        if brakes is not None and self.n_brakes:
            np.maximum(self._t_max, brakes.max(axis=0), out=self._t_max)
            self._t_sum += brakes.sum(axis=0)
            self._t_final = brakes[-1].copy()
            above = brakes > self.brake_temperature_limit
            self._n_above += above.sum(axis=0)
            self._n_any_above += int(np.count_nonzero(above.any(axis=1)))

    def update_reduced(
        self, n: int, *, ltr_axle, sideslip: float, roll: float, brake_temperature=None
    ) -> None:
        """Add ``n`` samples that the caller has already reduced: the largest |LTR| of each axle
        [-], the largest |sideslip| and |roll| [rad] over them, and the brake temperatures
        [degC] at their end (they stand for the whole chunk: drums change over minutes).

        The fast path of a caller that reduces at its own rate (the environment's control
        step): no validation, no tire forces, lateral acceleration, yaw rate, wheel lift or
        lateral offset (their statistics keep to the samples given in full). The maxima follow
        ``max(old, new)``, so a NaN in ``sideslip`` or ``roll`` is passed over as it would be by
        a running maximum in plain Python; one in ``ltr_axle`` propagates."""
        self.n += n
        np.maximum(self._max_ltr_axle, ltr_axle, out=self._max_ltr_axle)
        self._max_beta = max(self._max_beta, sideslip)
        self._max_roll = max(self._max_roll, roll)
        if brake_temperature is not None and self.n_brakes:
            bt = brake_temperature
            np.maximum(self._t_max, bt, out=self._t_max)
            self._t_sum += n * bt
            self._t_final = np.array(bt, dtype=float)
            above = bt > self.brake_temperature_limit
            self._n_above += n * above
            if above.any():
                self._n_any_above += n

    @property
    def max_abs_ltr_axle(self) -> tuple[float, ...]:
        """[-] largest |LTR| of each axle so far (a cheap read, without :meth:`summary`)."""
        return tuple(self._max_ltr_axle.tolist())

    @property
    def max_abs_sideslip(self) -> float:
        """[rad] largest |body sideslip| so far."""
        return self._max_beta

    @property
    def max_abs_roll(self) -> float:
        """[rad] largest |body roll| so far."""
        return self._max_roll

    @property
    def max_brake_temperature(self) -> float:
        """[degC] hottest brake so far (-inf before any sample, 0 brakes tracked included)."""
        return float(self._t_max.max()) if self.n_brakes else -math.inf

    def summary(self) -> SafetySummary:
        """Safety metrics of everything added since the last :meth:`reset` (the r.m.s. values
        and the tire statistics over the samples given in full)."""
        n, n_all = self._n_full, self.n

        def rms(s):
            return np.sqrt(s / n) if n else np.zeros_like(s)

        def tup(a):
            return tuple(float(x) for x in a)

        r = rms(self._sum2)
        tires = TireForceStats(
            *(tup(r[i]) for i in range(4)),
            *(tup(self._maxabs[i]) for i in range(4)),
            min_fz=tup(self._min_fz if n else np.zeros(self.n_wheels)),
        )
        brakes = None
        if self.n_brakes:
            zeros = np.zeros(self.n_brakes)
            brakes = BrakeTemperatureStats(
                limit=self.brake_temperature_limit,
                max=tup(self._t_max if n_all else zeros),
                mean=tup(self._t_sum / n_all if n_all else zeros),
                final=tup(self._t_final),
                time_above_limit=tup(self._n_above * self.dt),
                time_any_above_limit=self._n_any_above * self.dt,
            )
        return SafetySummary(
            dt=self.dt,
            n_samples=n_all,
            max_abs_ltr_axle=tup(self._max_ltr_axle),
            max_abs_ltr_vehicle=self._max_ltr,
            time_wheel_lift=self._n_lift * self.dt,
            max_abs_roll=self._max_roll,
            max_abs_sideslip=self._max_beta,
            max_abs_lateral_acceleration=self._max_ay,
            rms_lateral_acceleration=math.sqrt(self._sum2_ay / n) if n else 0.0,
            rms_roll=math.sqrt(self._sum2_roll / n) if n else 0.0,
            rms_sideslip=math.sqrt(self._sum2_beta / n) if n else 0.0,
            rms_slip_angle=tup(r[4]),
            max_abs_yaw_rate=self._max_r,
            max_abs_slip=tup(self._maxabs[4]),
            max_abs_slip_angle=tup(self._maxabs[5]),
            tires=tires,
            max_abs_lateral_offset=self._max_off if self.track_lateral_offset else None,
            rms_lateral_offset=(
                (math.sqrt(self._sum2_off / n) if n else 0.0) if self.track_lateral_offset else None
            ),
            brakes=brakes,
            max_abs_wheel_roll=tup(self._max_wroll) if self.track_wheel_roll else None,
            rms_wheel_roll=tup(rms(self._sum2_wroll)) if self.track_wheel_roll else None,
        )


def _bad_body(body):
    shapes = ", ".join(
        f"{k} {b.shape}"
        for k, b in zip(("roll", "sideslip", "lateral_acceleration", "yaw_rate"), body, strict=True)
    )
    raise ValueError(
        f"roll, sideslip, lateral_acceleration, yaw_rate must have the same shape, got {shapes}"
    )

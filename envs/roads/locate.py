"""World (x, y) -> station and offset (s, d) on a road's centreline: :class:`StationLocator`.

A hash of 2 m cells over the corridor gives a centreline sample near the point; a first-order
projection picks the nearest of the 0.25 m centreline samples, and the projection onto that
sample's osculating circle gives (s, d) to about 1e-6 m on clothoids and arcs (the error is
dk/ds u^3 / 6). Within a step of a curvature jump (an arc entered without a clothoid) the circle
would be off by |u kappa d|, so those points get three Newton iterations on the exact centreline
instead. The compiled contact kernel (:mod:`truckgym.envs.roads._fast`) reads the same tables.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from truckgym.envs.validation import broadcast, finite_array

_SAMPLE_STEP = 0.25  # [m] centreline sampling for the projection
_CELL = 2.0  # [m] hash-cell size for the first guess of the station
# cell keys ix * stride + iy, exact in float64 while |ix|, |iy| < 2^20 (+-2000 km of 2 m cells)
_KEY_STRIDE = float(1 << 21)


class StationLocator:
    """The centreline samples, cell hash and k-d tree of a road, and the projection of world
    points onto its centreline (a base of :class:`~truckgym.envs.roads.road.Road`: it needs
    ``spec``, ``length`` [m] and ``alignment``, and :meth:`_init_locator` run once they are
    set)."""

    def _init_locator(self) -> None:
        """Sample the centreline every 0.25 m and build the lookup tables of the projection."""
        n = max(2, math.ceil(self.length / _SAMPLE_STEP) + 1)
        self._h = self.length / (n - 1)  # [m]
        self._sc = np.linspace(0.0, self.length, n)
        x, y, hd, k = self.alignment.evaluate(self._sc)
        self._xc, self._yc, self._hd, self._kc = x, y, hd, k
        self._cos, self._sin = np.cos(hd), np.sin(hd)
        self._pc = x + 1j * y  # sample positions as complex numbers
        self._ec = np.exp(-1j * hd)  # multiplying by it rotates world into the sample frame
        # a curvature of exactly 0 is replaced by 1e-12 1/m: atan2(k t, 1 - k n) / k then equals
        # t / (1 - k n) to machine precision and no branch is needed
        self._ks = np.where(np.abs(k) < 1e-12, np.copysign(1e-12, k), k)
        self._inv_h = 1.0 / self._h
        # samples within one step of a curvature jump (an arc without clothoids): the circle of
        # such a sample is wrong by |u kappa d| on the far side of the joint, so their points
        # get a Newton refinement on the exact centreline
        els = self.spec.horizontal
        jumps = np.array(
            [
                self.alignment.starts[m]
                for m in range(1, len(els))
                if els[m - 1].k_end != els[m].k_start
            ]
        )
        if jumps.size:
            gap = np.min(np.abs(self._sc[:, None] - jumps[None, :]), axis=1)
            self._near_jump = gap <= 1.01 * self._h
        else:
            self._near_jump = None
        self._last = n - 1
        self._inv_cell = 1.0 / _CELL
        self._tree = cKDTree(np.column_stack([x, y]))
        self._build_hash()

    def _build_hash(self) -> None:
        """Map 2 m cells covering the corridor (plus one cell) to a centreline sample index."""
        half = self.spec.cross_section.corridor_half_width + _CELL
        step = 0.5 * _CELL
        s = np.arange(0.0, self.length + step, step)
        s = np.clip(s, 0.0, self.length)
        d = np.arange(-half, half + step, step)
        S, D = np.meshgrid(s, d, indexing="ij")
        x, y = self.world_xy(S.ravel(), D.ravel())
        keys = np.floor(x * self._inv_cell) * _KEY_STRIDE + np.floor(y * self._inv_cell)
        uniq, first = np.unique(keys, return_index=True)
        # a +inf sentinel keeps searchsorted's answer a valid index
        self._hash_keys = np.append(uniq, np.inf)
        idx = np.rint(S.ravel()[first] / self._h).astype(np.int64)
        self._hash_idx = np.append(idx, 0)

    def world_xy(self, s, d) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) of the point at station ``s``, offset ``d`` (exact centreline)."""
        s, d = broadcast({"s": finite_array("s", s), "d": finite_array("d", d)})
        x, y, hd, _ = self.alignment.evaluate(s)
        return x - d * np.sin(hd), y + d * np.cos(hd)

    def _project(self, p, i):
        """(s, d, s - s_i) of points ``p = x + i y`` from the osculating circle at sample i."""
        w = (p - self._pc[i]) * self._ec[i]  # rotate into the sample's frame: t + i n
        t, n = w.real, w.imag
        k = self._ks[i]
        a = 1.0 - k * n
        b = k * t
        ds = np.arctan2(b, a) / k
        d = (n + n - k * (n * n + t * t)) / (1.0 + np.hypot(a, b))
        return self._sc[i] + ds, d, ds

    def _locate(self, x, y):
        keys = np.floor(x * self._inv_cell) * _KEY_STRIDE + np.floor(y * self._inv_cell)
        pos = np.searchsorted(self._hash_keys, keys)
        i = self._hash_idx[pos]
        if not (self._hash_keys[pos] == keys).all():  # the last key is +inf: pos is valid
            # off the corridor: nearest centreline sample
            miss = self._hash_keys[pos] != keys
            i[miss] = self._tree.query(np.column_stack([x[miss], y[miss]]))[1]
        p = x + 1j * y
        # first guess from the hashed sample (a few metres away): first-order circle projection
        w = (p - self._pc[i]) * self._ec[i]
        s = self._sc[i] + w.real / (1.0 - self._ks[i] * w.imag)
        i = np.minimum(np.maximum(np.rint(s * self._inv_h).astype(np.int64), 0), self._last)
        s, d, ds = self._project(p, i)
        if self._near_jump is not None:
            flag = self._near_jump[i]
            if flag.any():
                s[flag], d[flag] = self._refine(x[flag], y[flag], s[flag])
        return s, d, i, ds

    def _refine(self, x, y, s):
        """Newton iterations for the foot point on the exact centreline (near curvature jumps,
        where position and heading are still continuous, so it converges)."""
        for _ in range(3):
            xc, yc, hd, k = self.alignment.evaluate(s)
            ch, sh = np.cos(hd), np.sin(hd)
            t = (x - xc) * ch + (y - yc) * sh
            n = (y - yc) * ch - (x - xc) * sh
            s = s + t / (1.0 - k * n)
        xc, yc, hd, _ = self.alignment.evaluate(s)
        return s, (y - yc) * np.cos(hd) - (x - xc) * np.sin(hd)

    def _xy(self, x, y):
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if x.shape != y.shape:
            x, y = broadcast({"x": x, "y": y})
        if not (np.isfinite(x).all() and np.isfinite(y).all()):
            finite_array("x", x)
            finite_array("y", y)
        shape = x.shape
        return x.ravel(), y.ravel(), shape

    def station_offset(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Station ``s`` [m] and lateral offset ``d`` [m, + left] of world points (x, y).
        Points before the start or past the end get ``s < 0`` or ``s > length``."""
        x, y, shape = self._xy(x, y)
        s, d, _, _ = self._locate(x, y)
        return s.reshape(shape), d.reshape(shape)


__all__ = ["StationLocator"]

"""A generated road and its queries (height, normal, adhesion, station/offset, grade, preview).

Surface model, with station ``s`` and lateral offset ``d`` (positive left of the centreline)::

    z(s, d) = z_c(s) + c(s) * clip(d, -w_p, w_p) - verge_slope * max(|d| - w_p, 0) + r(s, d)

``z_c`` the vertical alignment, ``c(s)`` the cross slope dz/dd (crossfall +0.02 drains to the
right edge; superelevation tilts towards the inside of curves), ``w_p`` the paved half-width
(carriageway and shoulder) and ``r`` the roughness: linear in ``s`` between profile samples and
linear in ``d`` between the right and left wheel tracks of the travel lane, held constant beyond
them (so the whole width sees the nearer track's profile).

World (x, y) -> (s, d), the projection onto the centreline, is the base
:class:`~truckgym.envs.roads.locate.StationLocator`.
"""

from __future__ import annotations

import math

import numpy as np

from truckgym.envs.roads import _fast
from truckgym.envs.roads.locate import _KEY_STRIDE as _KEY_STRIDE  # for _fast
from truckgym.envs.roads.locate import StationLocator
from truckgym.envs.roads.roughness import iso8608_profile
from truckgym.envs.roads.spec import RoadSpec
from truckgym.envs.roads.surface import theta_of
from truckgym.envs.validation import broadcast, finite_array


def _cross_slope_breakpoints(spec: RoadSpec, ha) -> tuple[np.ndarray, np.ndarray]:
    """Stations and values of the piecewise-linear cross slope c(s) = dz/dd [-].

    On each element c is linear between the values its end curvatures call for (normal crossfall
    on tangents, superelevation on arcs, so the runoff runs along the clothoids). Where the
    curvature jumps (an arc without clothoids), the change is spread over a runoff centred on the
    joint whose length keeps the carriageway edge within the JTG maximum relative gradient.
    """
    if spec.cross_slope is not None:  # explicit (an imported road's superelevation)
        pts = np.array(spec.cross_slope, dtype=float)
        return pts[:, 0].copy(), pts[:, 1].copy()
    xs = spec.cross_section
    lim = spec.limits

    def target(k: float) -> float:
        if k == 0.0:
            return xs.crossfall
        e = lim.superelevation(1.0 / abs(k), xs.crossfall, xs.max_superelevation)
        if e is None:
            return xs.crossfall
        return -e if k > 0.0 else e  # inside of the curve low

    elems = spec.horizontal
    starts = ha.starts
    vals = [(target(e.k_start), target(e.k_end)) for e in elems]

    def c_on(i: int, s: float) -> float:
        a, b = vals[i]
        return a + (b - a) * (s - starts[i]) / elems[i].length

    pts_s = [0.0]
    pts_c = [vals[0][0]]
    for i in range(1, len(elems)):
        b = starts[i]
        left, right = vals[i - 1][1], vals[i][0]
        if left == right:
            pts_s.append(b)
            pts_c.append(left)
            continue
        runoff = xs.half_width * abs(right - left) / lim.max_superelevation_gradient
        r = min(0.5 * runoff, 0.45 * elems[i - 1].length, 0.45 * elems[i].length)
        pts_s += [b - r, b + r]
        pts_c += [c_on(i - 1, b - r), c_on(i, b + r)]
    pts_s.append(ha.length)
    pts_c.append(vals[-1][1])
    return np.array(pts_s), np.array(pts_c)


class Road(StationLocator):
    """A road generated from a :class:`RoadSpec` (use :meth:`build`). All queries are
    vectorised; lengths in metres, angles in radians, grades and slopes as dz/ds."""

    def __init__(self, spec: RoadSpec, profiles: np.ndarray):
        self.spec = spec
        self.length = spec.length  # [m]
        self.alignment = spec.horizontal_alignment()
        self.vertical = spec.vertical_alignment()
        xs = spec.cross_section
        rs = spec.roughness
        # --- roughness tracks: profiles[0] left, profiles[1] right, sampled at s = i dx
        self.profiles = np.ascontiguousarray(profiles, dtype=float)  # [m], shape (2, n)
        self.dx = rs.dx  # [m]
        self._n_prof = self.profiles.shape[1]
        dprof = np.diff(self.profiles, axis=1)  # [m] per sample step
        # contiguous 1-D tables: fancy-indexing them is the cheapest gather numpy has
        self._pl, self._pr = self.profiles[0].copy(), self.profiles[1].copy()
        self._dpl, self._dpr = dprof[0].copy(), dprof[1].copy()
        self._inv_dx = 1.0 / self.dx
        self.track_offsets = (
            xs.lane_centre + 0.5 * rs.track_width,
            xs.lane_centre - 0.5 * rs.track_width,
        )  # (left, right) [m]
        self._d_left, self._d_right = self.track_offsets
        self._inv_b = 1.0 / rs.track_width
        self._paved = xs.paved_half_width
        self._verge_slope = xs.verge_slope
        # --- cross slope, piecewise linear
        self._cs_s, self._cs_c = _cross_slope_breakpoints(spec, self.alignment)
        seg = np.diff(self._cs_s)
        self._cs_rate = np.divide(np.diff(self._cs_c), seg, out=np.zeros_like(seg), where=seg > 0)
        # --- centreline samples, cell hash and k-d tree of the projection
        self._init_locator()
        self._build_segments()
        # --- adhesion
        self._theta_base = theta_of(spec.surface)
        self._theta_verge = theta_of(xs.verge_condition)
        self._zones = [(z.start, z.end, z.offset_min, z.offset_max, z.theta) for z in spec.zones]
        #: surface conditions of the road, indexed by :meth:`condition_index_sd`
        self.conditions = (spec.surface, xs.verge_condition, *(z.condition for z in spec.zones))

    # ------------------------------------------------------------------ construction
    @classmethod
    def build(cls, spec: RoadSpec, rng: np.random.Generator) -> Road:
        """Generate the road: geometry from ``spec``, roughness drawn from ``rng``."""
        if not isinstance(spec, RoadSpec):
            raise ValueError(f"spec must be a RoadSpec, got {type(spec).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        rs = spec.roughness
        n = math.ceil(spec.length / rs.dx - 1e-9) + 1
        if rs.road_class is None:
            profiles = np.zeros((2, n))
        else:
            profiles = iso8608_profile(
                rs.road_class,
                spec.length,
                rs.dx,
                rng,
                track_width=rs.track_width,
                n_min=rs.n_min,
                n_max=rs.n_max,
            )
        return cls(spec, profiles)

    @classmethod
    def from_opendrive(
        cls,
        path,
        road_id: str | int | None = None,
        lane: int | None = None,
        route=None,
        *,
        rng: np.random.Generator | None = None,
        **kwargs,
    ) -> Road:
        """The road of an ASAM OpenDRIVE file: road ``road_id`` (default the file's only road)
        or ``route`` (road ids in driving order, joined by their links); ``lane`` the travel
        lane's id (default the outermost driving lane in the direction of travel). Keyword
        arguments (``road_class``, ``surface``, ``zones``, ``design_speed``, ``cross_section``,
        ``name``) as for :func:`~truckgym.envs.roads.opendrive.opendrive_spec`, which gives the
        :class:`RoadSpec` alone (for an env's ``road_spec``); ``rng`` draws the roughness
        (default ``numpy.random.default_rng(0)``)."""
        from truckgym.envs.roads.opendrive import opendrive_spec

        spec = opendrive_spec(path, road_id, lane, route, **kwargs)
        return cls.build(spec, np.random.default_rng(0) if rng is None else rng)

    def to_opendrive(self, path):
        """Write the road (alignment, elevation, cross slope, lanes; not the roughness) as
        OpenDRIVE 1.6 to ``path``; returns the path."""
        from truckgym.envs.roads.opendrive import write_opendrive

        return write_opendrive(self, path)

    @classmethod
    def from_profile_csv(cls, path, *, rng: np.random.Generator | None = None, **kwargs) -> Road:
        """The road of a design-profile table (``docs/roads.md``, "Design-profile tables"):
        columns station [m], elevation [m], curvature [1/m], superelevation [-] and optionally
        lane_width [m]. Keyword arguments as for
        :func:`~truckgym.envs.roads.profile_csv.profile_csv_spec`."""
        from truckgym.envs.roads.profile_csv import profile_csv_spec

        spec = profile_csv_spec(path, **kwargs)
        return cls.build(spec, np.random.default_rng(0) if rng is None else rng)

    # ------------------------------------------------------------------ geometry along s
    def centreline(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, z) of the centreline at ``s`` (z without roughness)."""
        s = finite_array("s", s)
        x, y, _, _ = self.alignment.evaluate(s)
        return x, y, self.vertical.elevation(s)

    def heading(self, s) -> np.ndarray:
        """Heading of the centreline [rad], counter-clockwise from +x."""
        return self.alignment.heading(s)

    def curvature(self, s) -> np.ndarray:
        """Horizontal curvature [1/m], positive for left turns."""
        return self.alignment.curvature(s)

    def grade(self, s) -> np.ndarray:
        """Longitudinal grade dz/ds of the centreline [-], negative downhill."""
        return self.vertical.grade(s)

    def elevation(self, s) -> np.ndarray:
        """Centreline elevation without roughness [m]."""
        return self.vertical.elevation(s)

    def cross_slope(self, s) -> np.ndarray:
        """Cross slope dz/dd of the paved width [-] (positive: the left edge is higher)."""
        s = finite_array("s", s)
        return np.interp(s, self._cs_s, self._cs_c)

    def preview(self, s, distances) -> tuple[np.ndarray, np.ndarray]:
        """Grade [-] and curvature [1/m] at ``s + distances`` (stations held at the road's end
        and start beyond them); shape ``s.shape + distances.shape``."""
        s = finite_array("s", s)
        dist = finite_array("distances", distances)
        st = np.clip(s[..., None] + dist.ravel(), 0.0, self.length).reshape(s.shape + dist.shape)
        return self.vertical.grade(st), self.alignment.curvature(st)

    @property
    def downhill_extent(self) -> tuple[float, float] | None:
        """(start, end) stations [m] of the longest run of consecutive downhill grade sections,
        PVI to PVI; ``None`` if the road never descends."""
        best, run_start, s0 = None, None, 0.0
        for sec in (*self.spec.vertical, None):
            if sec is not None and sec.grade < 0.0:
                if run_start is None:
                    run_start = s0
            elif run_start is not None:
                if best is None or s0 - run_start > best[1] - best[0]:
                    best = (run_start, s0)
                run_start = None
            if sec is not None:
                s0 += sec.length
        return best

    def pose(self, s: float, offset: float | None = None) -> tuple[np.ndarray, float]:
        """Position (x, y, z on the surface) [m] and yaw [rad] at station ``s`` and lateral
        ``offset`` (default: centre of the travel lane), for placing the vehicle."""
        d = self.spec.cross_section.lane_centre if offset is None else offset
        x, y = self.world_xy(s, d)
        z = self.height_sd(s, d)
        return np.array([float(x), float(y), float(z)]), float(self.heading(s))

    # ------------------------------------------------------------------ surface in (s, d)
    def _build_segments(self) -> None:
        """Merge the vertical-alignment and cross-slope breakpoints into one table, so a height
        query needs a single search: on each segment z_c = z0 + g0 u + v u^2 / 2 (u = s - s0)
        and c = c0 + c1 u. Sentinel segments before 0 and from L on hold the end grade and cross
        slope (the road continues straight and level across)."""
        va = self.vertical
        inner = np.union1d(va._bs, self._cs_s)
        inner = inner[(inner >= 0.0) & (inner <= self.length)]
        s0 = np.concatenate(([-1.0], inner))
        mid = np.concatenate(([-0.5], 0.5 * (inner[:-1] + inner[1:]), [self.length + 0.5]))
        g0 = va.grade(np.maximum(s0, 0.0))
        g0[0] = va.grade(0.0)
        z0 = va.elevation(s0)
        v = va.vertical_curvature(mid)
        v[0] = v[-1] = 0.0
        c0 = np.interp(s0, self._cs_s, self._cs_c)
        j = np.clip(np.searchsorted(self._cs_s, mid, side="right") - 1, 0, len(self._cs_rate) - 1)
        c1 = np.where((mid < 0.0) | (mid > self.length), 0.0, self._cs_rate[j])
        self._seg_s0, self._seg_z0, self._seg_g0 = s0, z0, g0
        self._seg_v, self._seg_c0, self._seg_c1 = 0.5 * v, c0, c1
        self._seg_dv = v

    def _height_sd(self, s, d, grad: bool = False):
        j = np.maximum(np.searchsorted(self._seg_s0, s, side="right") - 1, 0)
        u = s - self._seg_s0[j]
        g0, hv, c1 = self._seg_g0[j], self._seg_v[j], self._seg_c1[j]
        c = self._seg_c0[j] + c1 * u
        dp = np.minimum(np.maximum(d, -self._paved), self._paved)
        outside = np.abs(d) - self._paved
        z = self._seg_z0[j] + u * (g0 + hv * u) + c * dp
        z -= self._verge_slope * np.maximum(outside, 0.0)
        # roughness: bilinear between the samples and the two tracks
        ur = s * self._inv_dx
        i = np.minimum(np.maximum(ur.astype(np.int64), 0), self._n_prof - 2)
        f = np.minimum(np.maximum(ur - i, 0.0), 1.0)
        p0, p1, q0, q1 = self._pl[i], self._dpl[i], self._pr[i], self._dpr[i]
        r_left = p0 + f * p1
        r_right = q0 + f * q1
        w = np.minimum(np.maximum((d - self._d_right) * self._inv_b, 0.0), 1.0)
        r_lr = r_left - r_right
        z += r_right + w * r_lr
        if not grad:
            return z
        inside = (ur >= 0.0) & (ur <= self._n_prof - 1)
        z_s = g0 + 2.0 * hv * u + c1 * dp + inside * (q1 + w * (p1 - q1)) * self._inv_dx
        between = (d > self._d_right) & (d < self._d_left)
        on_verge = outside > 0.0
        z_d = np.where(on_verge, -self._verge_slope * np.sign(d), c)
        z_d += between * r_lr * self._inv_b
        return z, z_s, z_d

    def height_sd(self, s, d) -> np.ndarray:
        """Surface height [m] at station ``s`` and offset ``d``."""
        s, d = broadcast({"s": finite_array("s", s), "d": finite_array("d", d)})
        return self._height_sd(s, d)

    def adhesion_sd(self, s, d) -> np.ndarray:
        """theta at station ``s`` and offset ``d``."""
        s, d = broadcast({"s": finite_array("s", s), "d": finite_array("d", d)})
        return self._theta_sd(s, d)

    def _theta_sd(self, s, d):
        theta = np.where(np.abs(d) > self._paved, self._theta_verge, self._theta_base)
        for s0, s1, d0, d1, th in self._zones:
            theta[(s >= s0) & (s < s1) & (d >= d0) & (d <= d1)] = th
        return theta

    def condition_index_sd(self, s, d) -> np.ndarray:
        """Index into :attr:`conditions` of the surface at (s, d): 0 carriageway and shoulders,
        1 verge, 2 + k zone k (the last zone covering a point wins, as for theta)."""
        s, d = broadcast({"s": finite_array("s", s), "d": finite_array("d", d)})
        label = np.where(np.abs(d) > self._paved, 1, 0)
        for k, (s0, s1, d0, d1, _) in enumerate(self._zones):
            label[(s >= s0) & (s < s1) & (d >= d0) & (d <= d1)] = 2 + k
        return label

    # ------------------------------------------------------------------ world queries
    def height(self, x, y) -> np.ndarray:
        """Surface height z [m] at world (x, y)."""
        x, y, shape = self._xy(x, y)
        s, d, _, _ = self._locate(x, y)
        return self._height_sd(s, d).reshape(shape)

    def height_normal(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Height z [m] and unit upward surface normal (shape ``(..., 3)``) at world (x, y).

        The normal is that of the piecewise bilinear surface the terrain mesh is built from
        (roughness included), from the chain rule ds/dx = T / (1 - kappa d), dd/dx = N.
        """
        x, y, shape = self._xy(x, y)
        s, d, i, ds = self._locate(x, y)
        z, normal = self._height_normal_at(s, d, i, ds, x.size)
        return z.reshape(shape), normal.reshape(*shape, 3)

    def _height_normal_at(self, s, d, i, ds, n):
        z, z_s, z_d = self._height_sd(s, d, grad=True)
        k = self._kc[i]
        hd = self._hd[i] + k * ds
        ch, sh = np.cos(hd), np.sin(hd)
        z_s /= 1.0 - k * d
        gx = z_s * ch - z_d * sh
        gy = z_s * sh + z_d * ch
        normal = np.empty((n, 3))
        inv = 1.0 / np.sqrt(1.0 + gx * gx + gy * gy)
        normal[:, 0] = -gx * inv
        normal[:, 1] = -gy * inv
        normal[:, 2] = inv
        return z, normal

    def contact(self, x, y, backend: str = "auto") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Height z [m], unit normal (shape ``(..., 3)``) and adhesion theta at world (x, y),
        with one station lookup for all three (the vehicle's per-step tire query).

        ``backend``: ``"numba"`` the compiled kernel of :mod:`truckgym.envs.roads._fast` (same
        results to rounding), ``"numpy"`` this reference implementation, ``"auto"`` (default)
        the kernel when numba is installed.
        """
        if backend != "numpy":
            if backend not in ("auto", "numba"):
                raise ValueError(f"backend must be 'auto', 'numpy' or 'numba', got {backend!r}")
            if _fast.AVAILABLE:
                return _fast.contact(self, x, y)
            if backend == "numba":
                raise ValueError("backend 'numba' needs numba installed")
        x, y, shape = self._xy(x, y)
        s, d, i, ds = self._locate(x, y)
        z, normal = self._height_normal_at(s, d, i, ds, x.size)
        theta = self._theta_sd(s, d)
        return z.reshape(shape), normal.reshape(*shape, 3), theta.reshape(shape)

    def normal(self, x, y) -> np.ndarray:
        """Unit upward surface normal at world (x, y), shape ``(..., 3)``."""
        return self.height_normal(x, y)[1]

    def adhesion(self, x, y) -> np.ndarray:
        """Adhesion factor theta (0, 1.2] at world (x, y)."""
        x, y, shape = self._xy(x, y)
        s, d, _, _ = self._locate(x, y)
        return self._theta_sd(s, d).reshape(shape)

    def lateral_breaks(self) -> np.ndarray:
        """Offsets [m] where z(s, .) has a kink: corridor and paved edges, wheel tracks."""
        xs = self.spec.cross_section
        b = [
            -xs.corridor_half_width,
            -xs.paved_half_width,
            *self.track_offsets[::-1],
            xs.paved_half_width,
            xs.corridor_half_width,
        ]
        return np.unique(np.array(b))


__all__ = ["Road"]

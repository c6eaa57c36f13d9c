"""The road corridor in PyBullet: static triangle-mesh tiles (collision) and coloured visual tiles.

Only this module of :mod:`truckgym.envs.roads` imports pybullet; every call names its
``physicsClientId``. The corridor (carriageway, shoulders and verges) is cut into tiles of
``tile_length`` metres along the station; each tile is one concave static mesh
(``GEOM_FORCE_CONCAVE_TRIMESH``, mass 0) whose vertices are stored relative to the tile's own
origin so that single-precision Bullet keeps sub-millimetre resolution kilometres from the world
origin. PyBullet caps one mesh at 131072 vertices and 524288 indices; a tile that would exceed
them raises instead of being silently truncated.

Visual tiles are coarser (``visual_step`` along s) and split by surface condition, each group a
collision-free body with the condition's colour, so wet patches, snow or ice show on the road.

``window=(behind, ahead)`` streams the tiles: :meth:`Terrain.update` keeps only the tiles within
that station window around the vehicle loaded; the default loads the whole road.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from truckgym.envs.roads.mesh import (
    collision_offsets,
    collision_stations,
    corridor_mesh,
    triangle_centres_sd,
)
from truckgym.envs.roads.road import Road
from truckgym.envs.roads.surface import rgba_of
from truckgym.envs.validation import scalar_in_range

#: PyBullet's per-shape limits for createCollisionShape / createVisualShape meshes (Linux build).
MAX_MESH_VERTICES = 131072
MAX_MESH_INDICES = 524288


class Terrain:
    """Road tiles loaded into one PyBullet client. Build with :func:`load_terrain`."""

    def __init__(
        self,
        road: Road,
        physics_client_id: int,
        *,
        tile_length: float = 200.0,
        track_cells: int = 3,
        visual: bool = True,
        visual_step: float = 1.0,
        window: tuple[float, float] | None = None,
    ):
        if not isinstance(road, Road):
            raise ValueError(f"road must be a Road, got {type(road).__name__}")
        if not isinstance(physics_client_id, int) or not p.isConnected(
            physicsClientId=physics_client_id
        ):
            raise ValueError(f"physics_client_id {physics_client_id!r} is not a connected client")
        self.road = road
        self.client = physics_client_id
        self.tile_length = scalar_in_range("tile_length", tile_length, 10.0, 2000.0)
        self.visual_step = scalar_in_range("visual_step", visual_step, road.dx, 20.0)
        self.visual = bool(visual)
        self.offsets = collision_offsets(road, track_cells)
        if window is not None:
            behind = scalar_in_range("window[0]", window[0], 0.0)
            ahead = scalar_in_range("window[1]", window[1], 0.0, lo_open=True)
            window = (behind, ahead)
        self.window = window
        n_tiles = max(1, math.ceil(road.length / self.tile_length - 1e-9))
        self.tile_edges = np.minimum(np.arange(n_tiles + 1) * self.tile_length, road.length)
        self.tile_edges[-1] = road.length
        #: tile index -> (collision body, collision shape, [visual bodies], [visual shapes])
        self.tiles: dict[int, tuple[int, int, list[int], list[int]]] = {}
        self.n_vertices = 0
        self.n_triangles = 0
        if window is None:
            for k in range(n_tiles):
                self._load_tile(k)
        else:
            self.update(0.0)

    @property
    def body_ids(self) -> list[int]:
        """Collision bodies of the loaded tiles, in station order."""
        return [self.tiles[k][0] for k in sorted(self.tiles)]

    @property
    def visual_body_ids(self) -> list[int]:
        return [b for k in sorted(self.tiles) for b in self.tiles[k][2]]

    def _load_tile(self, k: int) -> None:
        road, cid = self.road, self.client
        s0, s1 = float(self.tile_edges[k]), float(self.tile_edges[k + 1])
        stations = collision_stations(road, s0, s1)
        x0, y0 = road.world_xy(s0, 0.0)
        origin = np.array([float(x0), float(y0), float(road.elevation(s0))])
        verts, tris = corridor_mesh(road, stations, self.offsets, origin)
        if len(verts) > MAX_MESH_VERTICES or tris.size > MAX_MESH_INDICES:
            raise ValueError(
                f"tile_length {self.tile_length:g} m gives {len(verts)} vertices / {tris.size} "
                f"indices per tile, above PyBullet's {MAX_MESH_VERTICES} / {MAX_MESH_INDICES}: "
                "use shorter tiles"
            )
        shape = p.createCollisionShape(
            p.GEOM_MESH,
            vertices=verts.tolist(),
            indices=tris.ravel().tolist(),
            flags=p.GEOM_FORCE_CONCAVE_TRIMESH,
            physicsClientId=cid,
        )
        if shape < 0:
            raise RuntimeError(f"PyBullet refused the collision mesh of tile {k}")
        vis_bodies: list[int] = []
        vis_shapes: list[int] = []
        groups = self._visual_groups(s0, s1, origin) if self.visual else []
        first_visual = -1
        if groups:
            first_visual = groups[0]
            vis_shapes.append(groups[0])
        body = p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=shape,
            baseVisualShapeIndex=first_visual,
            basePosition=origin.tolist(),
            physicsClientId=cid,
        )
        for vs in groups[1:]:
            vis_shapes.append(vs)
            vis_bodies.append(
                p.createMultiBody(
                    baseMass=0.0,
                    baseCollisionShapeIndex=-1,
                    baseVisualShapeIndex=vs,
                    basePosition=origin.tolist(),
                    physicsClientId=cid,
                )
            )
        self.tiles[k] = (body, shape, vis_bodies, vis_shapes)
        self.n_vertices += len(verts)
        self.n_triangles += len(tris)

    def _visual_groups(self, s0: float, s1: float, origin: np.ndarray) -> list[int]:
        """Visual shapes of one tile, one per surface condition present, largest first."""
        road, cid = self.road, self.client
        n = max(1, math.ceil((s1 - s0) / self.visual_step - 1e-9))
        st = [np.linspace(s0, s1, n + 1)]
        offs = [
            road.lateral_breaks(),
            [-road.spec.cross_section.half_width, road.spec.cross_section.half_width],
        ]
        half = road.spec.cross_section.corridor_half_width
        for z in road.spec.zones:
            st.append([v for v in (z.start, z.end) if s0 < v < s1])
            offs.append([v for v in (z.offset_min, z.offset_max) if -half < v < half])
        stations = np.unique(np.concatenate(st))
        offsets = np.unique(np.concatenate(offs))
        verts, tris = corridor_mesh(road, stations, offsets, origin)
        cs, cd = triangle_centres_sd(stations, offsets)
        label = road.condition_index_sd(cs, cd)
        out = []
        for lab in sorted(np.unique(label), key=lambda v: -np.count_nonzero(label == v)):
            sel = tris[label == lab]
            used, inverse = np.unique(sel.ravel(), return_inverse=True)
            vs = p.createVisualShape(
                p.GEOM_MESH,
                vertices=verts[used].tolist(),
                indices=inverse.astype(np.int32).tolist(),
                rgbaColor=list(rgba_of(road.conditions[int(lab)])),
                specularColor=[0.05, 0.05, 0.05],
                physicsClientId=cid,
            )
            if vs < 0:
                raise RuntimeError("PyBullet refused a visual mesh of the road")
            out.append(vs)
        return out

    def _unload_tile(self, k: int) -> None:
        body, shape, vis_bodies, _vis_shapes = self.tiles.pop(k)
        for b in (body, *vis_bodies):
            p.removeBody(b, physicsClientId=self.client)
        p.removeCollisionShape(shape, physicsClientId=self.client)

    def update(self, station: float) -> None:
        """Streaming mode: load the tiles within ``window`` of ``station`` [m], drop the rest."""
        if self.window is None:
            return
        s = scalar_in_range("station", station)
        lo, hi = s - self.window[0], s + self.window[1]
        want = {
            k
            for k in range(len(self.tile_edges) - 1)
            if self.tile_edges[k + 1] >= lo and self.tile_edges[k] <= hi
        }
        for k in sorted(set(self.tiles) - want):
            self._unload_tile(k)
        for k in sorted(want - set(self.tiles)):
            self._load_tile(k)

    def remove(self) -> None:
        """Remove every loaded tile from the client."""
        for k in sorted(self.tiles):
            self._unload_tile(k)


def load_terrain(road: Road, physics_client_id: int, **kwargs) -> Terrain:
    """Load ``road`` into the PyBullet client; keyword arguments as for :class:`Terrain`."""
    return Terrain(road, physics_client_id, **kwargs)


def ray_heights(
    physics_client_id: int, x, y, z_from, z_to, *, body_ids: list[int] | None = None
) -> np.ndarray:
    """Heights [m] where vertical rays from ``z_from`` down to ``z_to`` first hit, NaN for a
    miss. ``body_ids`` restricts the hits to those bodies. Batches of 8192 rays: PyBullet
    3.2.x returns only 16383 results for a full batch of 16384."""
    x, y, z_from, z_to = np.broadcast_arrays(*(np.asarray(a, float) for a in (x, y, z_from, z_to)))
    start = np.column_stack([x.ravel(), y.ravel(), z_from.ravel()])
    end = np.column_stack([x.ravel(), y.ravel(), z_to.ravel()])
    out = np.full(len(start), np.nan)
    allowed = None if body_ids is None else set(body_ids)
    chunk = 8192
    for a in range(0, len(start), chunk):
        hits = p.rayTestBatch(
            start[a : a + chunk].tolist(),
            end[a : a + chunk].tolist(),
            physicsClientId=physics_client_id,
        )
        if len(hits) != len(start[a : a + chunk]):
            raise RuntimeError(
                f"rayTestBatch returned {len(hits)} results for {len(start[a : a + chunk])} rays"
            )
        for j, h in enumerate(hits):
            if h[0] >= 0 and (allowed is None or h[0] in allowed):
                out[a + j] = h[3][2]
    return out.reshape(x.shape)


__all__ = ["MAX_MESH_INDICES", "MAX_MESH_VERTICES", "Terrain", "load_terrain", "ray_heights"]

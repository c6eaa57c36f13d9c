"""Rendering of the truckgym environments: a chase camera, headless or in the PyBullet GUI.

``rgb_array``: :class:`ChaseCamera` renders with ``ER_TINY_RENDERER`` (PyBullet's software
rasteriser), so it works on a CPU-only machine without a display. ``human``: the physics
client is a GUI client (:func:`connect`) and :func:`follow` points its camera at the truck.
PyBullet's GUI ends the whole process when it cannot open a display, so :func:`connect` checks
for one first and raises instead. The camera numbers are display choices, not physics.
"""

from __future__ import annotations

import logging
import math
import os
import sys

import numpy as np
import pybullet as pb

log = logging.getLogger(__name__)

#: chase camera: eye this far behind and above the front axle [m], looking at a point ahead
CAMERA_BEHIND = 22.0  # [m]
CAMERA_ABOVE = 7.0  # [m]
CAMERA_LOOK_AHEAD = 10.0  # [m]
CAMERA_FOV = 50.0  # [deg] vertical field of view
CAMERA_FAR = 600.0  # [m] far clipping plane: the road is visible that far ahead
DEFAULT_SIZE = (480, 270)  # (width, height) [px]


def display_available() -> bool:
    """Whether a PyBullet GUI can open (on Linux: an X or Wayland display is set)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def connect(render_mode: str | None) -> int:
    """A new physics client: GUI for ``"human"``, DIRECT otherwise."""
    if render_mode == "human":
        if not display_available():
            raise RuntimeError(
                "render_mode='human' opens the PyBullet GUI and needs a display (DISPLAY is "
                "not set); use render_mode='rgb_array' on a headless machine"
            )
        cid = pb.connect(pb.GUI)
        if cid >= 0:
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=cid)
    else:
        cid = pb.connect(pb.DIRECT)
    if cid < 0:
        raise RuntimeError(f"PyBullet could not open a {render_mode or 'DIRECT'} client")
    return cid


class ChaseCamera:
    """An RGB image from behind the truck, as a (height, width, 3) uint8 array."""

    def __init__(self, client_id: int, width: int = DEFAULT_SIZE[0], height: int = DEFAULT_SIZE[1]):
        for name, v in (("width", width), ("height", height)):
            if isinstance(v, bool) or not isinstance(v, int) or not 16 <= v <= 4096:
                raise ValueError(f"{name} must be an integer in [16, 4096] px, got {v!r}")
        self.client = client_id
        self.width, self.height = width, height
        self._projection = pb.computeProjectionMatrixFOV(
            CAMERA_FOV, width / height, 0.5, CAMERA_FAR, physicsClientId=client_id
        )

    def rgb(self, position, yaw: float) -> np.ndarray:
        """Render with the eye behind ``position`` [m] (front axle) along ``yaw`` [rad]."""
        x, y, z = (float(v) for v in position)
        c, s = math.cos(yaw), math.sin(yaw)
        eye = [x - CAMERA_BEHIND * c, y - CAMERA_BEHIND * s, z + CAMERA_ABOVE]
        target = [x + CAMERA_LOOK_AHEAD * c, y + CAMERA_LOOK_AHEAD * s, z + 1.5]
        view = pb.computeViewMatrix(eye, target, [0.0, 0.0, 1.0], physicsClientId=self.client)
        _, _, rgba, _, _ = pb.getCameraImage(
            self.width,
            self.height,
            view,
            self._projection,
            shadow=0,
            renderer=pb.ER_TINY_RENDERER,
            physicsClientId=self.client,
        )
        img = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)
        return np.ascontiguousarray(img[:, :, :3])


def follow(client_id: int, position, yaw: float) -> None:
    """Point the GUI camera of ``client_id`` at the truck from behind."""
    pb.resetDebugVisualizerCamera(
        cameraDistance=CAMERA_BEHIND,
        cameraYaw=math.degrees(yaw) - 90.0,  # PyBullet's camera yaw 0 looks along +y
        cameraPitch=-math.degrees(math.atan2(CAMERA_ABOVE, CAMERA_BEHIND)),
        cameraTargetPosition=[float(v) for v in position],
        physicsClientId=client_id,
    )


__all__ = ["DEFAULT_SIZE", "ChaseCamera", "connect", "display_available", "follow"]


class Terrain:
    """The terrain mesh of an env's road in its client (``visual``: with the road's colours),
    for the ``bullet`` tires and for rendering. A road is loaded whole: streaming tiles would
    load (and leak) meshes every episode, and nothing is gained for a road that is reused.
    ``mesh`` is the loaded terrain (None before the first), ``key`` the road it shows."""

    def __init__(self, client_id: int, *, visual: bool):
        self.cid, self.visual = client_id, visual
        self.mesh = self.key = None
        self._warned = False  # about PyBullet's mesh memory (once per env)

    def load(self, road, key) -> None:
        """Show ``road`` (known by ``key``), replacing the mesh of the last one."""
        from truckgym.envs.roads.terrain import load_terrain

        if self.mesh is not None:
            self.mesh.remove()  # its bodies leave the client (their memory does not)
            self.mesh = self.key = None
            if not self._warned:
                self._warned = True
                log.warning(
                    "a new road for a terrain: PyBullet keeps the memory of removed meshes "
                    "(about 120 MB per 3.7 km road), so a scenario that changes every "
                    "episode grows this process with rendering or 'bullet' tires"
                )
        self.mesh = load_terrain(road, self.cid, visual=self.visual)
        self.key = key

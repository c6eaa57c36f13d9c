"""The fifth wheel as a joint of one multibody, or as a constraint between two: a measurement.

``python -m truckgym.envs.vehicle.coupling_study`` loads the tractor-semitrailer twice in one
run: (a) as the one multibody ``urdf_articulated.py`` builds (the coupling is the free
``fifth_yaw`` and ``fifth_pitch`` joints: reduced coordinates, nothing to drift), and (b) as two
multibodies, the tractor and the semitrailer, joined at the kingpin by a PyBullet
point-to-point constraint (maximal coordinates at the coupling, held by the solver). Both stand
on a plane on Bullet's own wheel contacts (the same for both, so only the coupling differs) and
settle under the laden trailer's kingpin load. It prints the cost of a physics step and the
coupling's gap (the distance between the two bodies' kingpin points) for each. The vehicle
uses (a): measured, the same cost (within the run-to-run noise) and no gap, where the
constraint opens by about 6 cm under the 15 t kingpin load.
"""

from __future__ import annotations

import argparse
import logging
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet as pb

from truckgym.envs.vehicle.params import G

log = logging.getLogger(__name__)


def _split(text: str) -> tuple[str, str]:
    """The tractor's URDF (without the coupling and the trailer) and the trailer's (its deck
    as the root) from the combination's."""
    root = ET.fromstring(text)
    joints = {j.get("name"): j for j in root.iter("joint")}
    children: dict[str, list] = {}
    for j in joints.values():
        children.setdefault(j.find("parent").get("link"), []).append(j)
    below, todo = set(), ["fifth_link"]
    while todo:
        link = todo.pop()
        below.add(link)
        todo += [j.find("child").get("link") for j in children.get(link, [])]

    def robot(name, keep_link, keep_joint):
        r = ET.Element("robot", name=name)
        for el in root:
            if (el.tag == "link" and keep_link(el.get("name"))) or (
                el.tag == "joint" and keep_joint(el)
            ):
                r.append(el)
        return ET.tostring(r, encoding="unicode")

    tractor = robot(
        "tractor", lambda n: n not in below, lambda j: j.find("child").get("link") not in below
    )
    trailer = robot(
        "trailer",
        lambda n: n in below and n != "fifth_link",
        lambda j: j.find("parent").get("link") in below - {"fifth_link"},
    )
    return tractor, trailer


def _free(body: int, cid: int) -> None:
    n = pb.getNumJoints(body, physicsClientId=cid)
    pb.setJointMotorControlArray(
        body, list(range(n)), pb.VELOCITY_CONTROL, forces=[0.0] * n, physicsClientId=cid
    )


def run(steps: int = 2400, hz: float = 240.0) -> dict:
    """Both couplings standing for ``steps`` physics steps at ``hz`` (the kingpin carries the
    laden trailer's 15 t); returns the step cost [us] and the largest coupling gap [m] of
    each."""
    from truckgym.envs.vehicle.config import VehicleConfig
    from truckgym.envs.vehicle.urdf import urdf_file

    cfg = VehicleConfig.from_preset("tractor_semitrailer_6axle")
    p = cfg.body
    kingpin = np.array([p.fifth_wheel_x, 0.0, p.fifth_wheel_height])  # [m] world at rest
    out = {}
    folder = Path(tempfile.mkdtemp(prefix="truckgym-coupling-"))
    tractor_text, trailer_text = _split(cfg.urdf())
    (folder / "tractor.urdf").write_text(tractor_text)
    (folder / "trailer.urdf").write_text(trailer_text)
    for case in ("joint", "constraint"):
        cid = pb.connect(pb.DIRECT)
        try:
            pb.setGravity(0, 0, -G, physicsClientId=cid)
            pb.setTimeStep(1.0 / hz, physicsClientId=cid)
            plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=cid)
            pb.createMultiBody(0, plane, physicsClientId=cid)
            if case == "joint":
                body = pb.loadURDF(urdf_file(p), [0, 0, 0.0], physicsClientId=cid)
                _free(body, cid)

                def gap():
                    return 0.0  # reduced coordinates: the coupling is exact by construction
            else:
                tractor = pb.loadURDF(str(folder / "tractor.urdf"), [0, 0, 0], physicsClientId=cid)
                trailer = pb.loadURDF(
                    str(folder / "trailer.urdf"), kingpin.tolist(), physicsClientId=cid
                )
                for b in (tractor, trailer):
                    _free(b, cid)
                com_t = np.array(pb.getBasePositionAndOrientation(tractor, physicsClientId=cid)[0])
                com_s = np.array(pb.getBasePositionAndOrientation(trailer, physicsClientId=cid)[0])
                c = pb.createConstraint(
                    tractor,
                    -1,
                    trailer,
                    -1,
                    pb.JOINT_POINT2POINT,
                    [0, 0, 0],
                    (kingpin - com_t).tolist(),
                    (kingpin - com_s).tolist(),
                    physicsClientId=cid,
                )
                pb.changeConstraint(c, maxForce=1e9, physicsClientId=cid)

                def gap(
                    tractor=tractor, trailer=trailer, a=kingpin - com_t, b=kingpin - com_s, cid=cid
                ):
                    pa, qa = pb.getBasePositionAndOrientation(tractor, physicsClientId=cid)
                    pc, qc = pb.getBasePositionAndOrientation(trailer, physicsClientId=cid)
                    ra = np.array(pb.getMatrixFromQuaternion(qa)).reshape(3, 3)
                    rc = np.array(pb.getMatrixFromQuaternion(qc)).reshape(3, 3)
                    return float(np.linalg.norm(np.array(pa) + ra @ a - np.array(pc) - rc @ b))

            worst, t0 = 0.0, time.perf_counter()
            for k in range(steps):
                pb.stepSimulation(physicsClientId=cid)
                if k % 10 == 0:
                    worst = max(worst, gap())
            us = (time.perf_counter() - t0) / steps * 1e6
            out[case] = {"us_per_step": us, "max_gap_m": worst}
            log.info("  %-10s %7.1f us/step  largest coupling gap %.2e m", case, us, worst)
        finally:
            pb.disconnect(physicsClientId=cid)
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=int, default=2400, help="physics steps per case")


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))

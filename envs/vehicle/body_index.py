"""The PyBullet indices of a layout's links and joints in one loaded truck body."""

from __future__ import annotations

from dataclasses import dataclass

import pybullet as pb

from truckgym.envs.vehicle.layout import Layout


@dataclass(frozen=True)
class BodyIndex:
    """PyBullet indices of the layout's links and joints in one loaded body."""

    links: dict  # name -> link index (the chassis is -1)
    joints: dict  # name -> joint index
    wheel_idx: list  # per wheel
    carrier_idx: list  # per wheel: its carrier link
    susp_idx: list  # suspension joints, layout order
    steer_idx: list  # (left, right) knuckles
    spin_idx: list  # per wheel

    @property
    def joint_idx(self) -> list:
        """The joints the truck applies forces to: suspension, then steering."""
        return self.susp_idx + self.steer_idx

    @property
    def carrier_links(self) -> list:
        """The distinct carrier links in the order their wheels first appear."""
        return list(dict.fromkeys(self.carrier_idx))

    @classmethod
    def of(cls, body: int, cid: int, lay: Layout, path: str) -> BodyIndex:
        links = {"chassis": -1}
        joints = {}
        for j in range(pb.getNumJoints(body, physicsClientId=cid)):
            info = pb.getJointInfo(body, j, physicsClientId=cid)
            joints[info[1].decode()] = j
            links[info[12].decode()] = j
        need_links = ("chassis", "cab", *lay.wheel_links, *lay.carrier_links)
        need_joints = (*lay.joints, *lay.spin_joints)
        missing = [n for n in need_links if n not in links]
        missing += [n for n in need_joints if n not in joints]
        if missing:
            pb.removeBody(body, physicsClientId=cid)
            raise ValueError(f"URDF {path} lacks required links/joints: {missing}")
        return cls(
            links=links,
            joints=joints,
            wheel_idx=[links[n] for n in lay.wheel_links],
            carrier_idx=[links[n] for n in lay.carriers],
            susp_idx=[joints[n] for n in lay.suspension_joints],
            steer_idx=[joints[n] for n in lay.steer_joints],
            spin_idx=[joints[n] for n in lay.spin_joints],
        )


__all__ = ["BodyIndex"]

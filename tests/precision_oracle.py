"""An oracle for the closed-to-printed-precision files (tests/data/precision/): numpy and
``xml.etree`` alone, no Pinocchio and no gcasing.

The URDF's joints composed along the tree (``T_child = T_parent · T_origin · Rot(axis,
q)``, roll-pitch-yaw as URDF defines it: ``Rz(yaw) Ry(pitch) Rx(roll)``), each ``3d``
loop of the sidecar's ``closed_loop`` the difference of its two frames' origins; the
closure Jacobian by central differences; its rank and the least-squares residual by
Levenberg–Marquardt from q = 0.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import yaml


def _rotation(rpy: list[float]) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _about(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation by ``angle`` about the unit ``axis``."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


class Oracle:
    """The file ``urdf`` with the loops of the sidecar ``loops``."""

    def __init__(self, urdf: Path, loops: Path) -> None:
        root = ET.parse(urdf).getroot()
        self.joints = []  # (name, parent, child, R, p, axis or None)
        for joint in root.iter("joint"):
            origin = joint.find("origin")
            xyz = (
                [float(w) for w in origin.get("xyz", "0 0 0").split()]
                if origin is not None
                else [0.0] * 3
            )
            rpy = (
                [float(w) for w in origin.get("rpy", "0 0 0").split()]
                if origin is not None
                else [0.0] * 3
            )
            axis = None
            if joint.get("type") == "revolute":
                element = joint.find("axis")
                a = np.array([float(w) for w in element.get("xyz", "1 0 0").split()])
                axis = a / np.linalg.norm(a)
            parent = joint.find("parent").get("link")  # type: ignore[union-attr]
            child = joint.find("child").get("link")  # type: ignore[union-attr]
            self.joints.append(
                (joint.get("name"), parent, child, _rotation(rpy), np.array(xyz), axis)
            )
        self.movable = [j[0] for j in self.joints if j[5] is not None]
        sidecar = yaml.safe_load(loops.read_text(encoding="utf-8"))
        self.loops = [tuple(pair) for pair in sidecar["closed_loop"]]

    def links(self, q: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Every link's world (R, p) at joint values ``q`` (ordered as :attr:`movable`)."""
        values = dict(zip(self.movable, q, strict=True))
        out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        children = {j[2] for j in self.joints}
        for j in self.joints:
            if j[1] not in children:
                out.setdefault(j[1], (np.eye(3), np.zeros(3)))
        pending = list(self.joints)
        while pending:
            for j in list(pending):
                name, parent, child, R, p, axis = j
                if parent in out:
                    Rp, pp = out[parent]
                    Rc = Rp @ R
                    if axis is not None:
                        Rc = Rc @ _about(axis, values[name])
                    out[child] = (Rc, pp + Rp @ p)
                    pending.remove(j)
        return out

    def residual(self, q: np.ndarray) -> np.ndarray:
        links = self.links(q)
        return np.concatenate([links[b][1] - links[a][1] for a, b in self.loops])

    def jacobian(self, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
        columns = []
        for k in range(len(q)):
            e = np.zeros(len(q))
            e[k] = h
            columns.append((self.residual(q + e) - self.residual(q - e)) / (2 * h))
        return np.array(columns).T

    def mobility(self, q: np.ndarray, rtol: float = 1e-6) -> int:
        """Joints less the closure Jacobian's rank (singular values above ``rtol`` of the
        largest)."""
        s = np.linalg.svd(self.jacobian(q), compute_uv=False)
        return len(q) - int(np.sum(s > rtol * s[0]))

    def least_squares(self, q: np.ndarray, steps: int = 60) -> tuple[np.ndarray, float]:
        """Levenberg–Marquardt on ``‖residual‖`` from ``q``: the configuration and the
        largest loop gap (metres) it ends with."""
        mu = 1e-6
        r = self.residual(q)
        for _ in range(steps):
            J = self.jacobian(q)
            step = -np.linalg.solve(J.T @ J + mu * np.eye(len(q)), J.T @ r)
            r_new = self.residual(q + step)
            if r_new @ r_new < r @ r:
                q, r, mu = q + step, r_new, mu / 3
            else:
                mu *= 10
        gaps = np.linalg.norm(r.reshape(-1, 3), axis=1)
        return q, float(np.max(gaps))

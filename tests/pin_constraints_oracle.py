"""An independent closure-Jacobian rank for URDF + Gepetto sidecar files: Pinocchio's
own constraint models, built as Gepetto's loader builds them.

The loader (github.com/Gepetto/example-parallel-robots, ``example_parallel_robots/
loader_tools.py``, ``completeRobotLoader``, commit 52e64b3) reads the URDF with
Pinocchio, rebuilds the tree with the sidecar's ``joint_name``/``joint_type``
(``SPHERICAL`` a ball, ``UJOINT_AB`` a revolute about the joint frame's A axis then one
about B, ``FIXED`` locked by ``buildReducedModel`` at the neutral configuration) and
makes each ``closed_loop`` pair a ``pin.RigidConstraintModel`` (``CONTACT_3D`` for type
``'3D'``/``'3d'``, else ``CONTACT_6D``) between the two frames' parent joints at the
frames' placements, in the ``LOCAL`` reference frame. The Jacobian of each is
``pin.getConstraintJacobian`` after ``pin.computeJointJacobians`` and the constraint's
``calc`` (which places its two contact frames at the configuration; without it the
Jacobian is taken at the placements of the last ``calc``, the identity for a new
``RigidConstraintData``).

This module is written from that description, not from gcasing's loader
(``gcasing.model.loops``): it shares no code with it. Upstream's later ``simplifyModel``
(three massless concurrent axis-aligned revolutes merged into a ball) is left out: it
keeps the rank wherever the three axes are independent. gcasing's additions to the
loop types (``5d``, ``cylindrical``, ``planar``) have no Pinocchio constraint model and
are refused here. A URDF ``<mimic>`` (the follower's ``q = multiplier · q_leader +
offset``, URDF's joint specification) is one more row, ``e_follower − multiplier ·
e_leader``, read from the XML here (Pinocchio's constraint models have no mimic); an
onshape-to-robot ``closing_*`` revolute (two points, ``_1``/``_2``
and ``_1_z``/``_2_z``) is two ``CONTACT_3D`` models, as its MuJoCo exporter writes two
``connect`` constraints.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml


def _axis_joint(pin: Any, letter: str) -> Any:
    return {"X": pin.JointModelRX, "Y": pin.JointModelRY, "Z": pin.JointModelRZ}[letter]()


def retyped_model(model: Any, kinds: Mapping[str, str]) -> Any:
    """``model`` with each joint of ``kinds`` (name -> SPHERICAL, FIXED, UJOINT_AB,
    CARDAN) rebuilt as the loader does; joints ``kinds`` does not name are kept."""
    import pinocchio as pin

    kinds = {k: ("UJOINT_XY" if v.upper() == "CARDAN" else v.upper()) for k, v in kinds.items()}
    out = pin.Model()
    new_id: dict[str, int] = {"universe": 0}
    locked: list[int] = []
    for jid in range(1, model.njoints):
        name = str(model.names[jid])
        parent = new_id[str(model.names[model.parents[jid]])]
        kind = kinds.get(name)
        placement = model.jointPlacements[jid]
        if kind == "SPHERICAL":
            joint = pin.JointModelSpherical()
        elif kind is not None and kind.startswith("UJOINT"):
            parent = out.addJoint(
                parent, _axis_joint(pin, kind[-2]), placement, f"{name}_{kind[-2]}"
            )
            joint, placement = _axis_joint(pin, kind[-1]), pin.SE3.Identity()
        else:
            joint = model.joints[jid]
        key = f"{name}_{kind[-1]}" if kind is not None and kind.startswith("UJOINT") else name
        new_id[name] = out.addJoint(parent, joint, placement, key)
        out.appendBodyToJoint(new_id[name], model.inertias[jid], pin.SE3.Identity())
        if kind == "FIXED":
            locked.append(new_id[name])
    for frame in list(model.frames)[1:]:
        owner = new_id[str(model.names[frame.parentJoint])]
        out.addFrame(pin.Frame(str(frame.name), owner, frame.placement, frame.type), False)
    if locked:
        out = pin.buildReducedModel(out, locked, pin.neutral(out))
    return out


def constraint_models(model: Any, pairs: Sequence[tuple[str, str, str]]) -> list[Any]:
    """One ``pin.RigidConstraintModel`` per ``(frame_a, frame_b, kind)``: ``CONTACT_3D``
    for kind ``3d``, ``CONTACT_6D`` for ``6d`` (any case), between the frames' parent
    joints at their placements, LOCAL, as the loader places them."""
    import pinocchio as pin

    out = []
    for a, b, kind in pairs:
        fa, fb = model.frames[model.getFrameId(a)], model.frames[model.getFrameId(b)]
        contact = {"3d": pin.ContactType.CONTACT_3D, "6d": pin.ContactType.CONTACT_6D}[
            kind.lower()
        ]
        out.append(
            pin.RigidConstraintModel(
                contact,
                model,
                fa.parentJoint,
                fa.placement,
                fb.parentJoint,
                fb.placement,
                pin.ReferenceFrame.LOCAL,
            )
        )
    return out


def constraints_jacobian(model: Any, constraints: Sequence[Any], q: np.ndarray) -> np.ndarray:
    """The stacked ``pin.getConstraintJacobian`` of ``constraints`` at ``q``."""
    import pinocchio as pin

    data = model.createData()
    pin.computeJointJacobians(model, data, q)  # also the joint placements data.oMi
    blocks = []
    for c in constraints:
        cdata = c.createData()
        c.calc(model, data, cdata)  # the contact placements oMc1, oMc2 at q
        blocks.append(np.asarray(pin.getConstraintJacobian(model, data, c, cdata)))
    return np.vstack(blocks)


def rank(matrix: np.ndarray, rtol: float = 1e-8) -> int:
    s = np.linalg.svd(matrix, compute_uv=False)
    return int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0


class Oracle:
    """A URDF file read with its loops as Pinocchio constraint models: ``model``,
    ``constraints``; :meth:`rank_at` the closure Jacobian's rank at a configuration
    given by joint name (each joint's ``q`` coordinates)."""

    def __init__(self, urdf: Path, sidecar: Path | None = None) -> None:
        import pinocchio as pin

        raw_model = pin.buildModelFromUrdf(str(urdf))
        if sidecar is not None:
            raw = yaml.safe_load(sidecar.read_text(encoding="utf-8"))
            names = [str(n) for n in raw_model.names]
            kinds = {
                n: t
                for n, t in zip(raw.get("joint_name", []), raw.get("joint_type", []), strict=True)
                if n in names  # upstream skips a name the URDF lacks
            }
            self.model = retyped_model(raw_model, kinds)
            pairs = raw["closed_loop"]
            types = raw.get("type", ["6d"] * len(pairs))
            self.pairs = [(a, b, t) for (a, b), t in zip(pairs, types, strict=True)]
        else:  # onshape-to-robot closing_* frames
            self.model = raw_model
            frames = {str(f.name) for f in raw_model.frames}
            self.pairs = []
            for name in sorted(frames):
                if name.startswith("closing_") and name.endswith(("_1", "_1_z")):
                    partner = name[:-2] + "_2" if name.endswith("_1") else name[:-4] + "_2_z"
                    self.pairs.append((name, partner, "3d"))
        self.constraints = constraint_models(self.model, self.pairs)
        self.mimics = _mimics(urdf)

    def configuration(self, values: Mapping[str, np.ndarray]) -> np.ndarray:
        """The oracle model's ``q`` from each joint's coordinates by name (missing: neutral)."""
        import pinocchio as pin

        q = np.asarray(pin.neutral(self.model), dtype=float).copy()
        for jid in range(1, self.model.njoints):
            name = str(self.model.names[jid])
            joint = self.model.joints[jid]
            if name in values:
                q[joint.idx_q : joint.idx_q + joint.nq] = values[name]
        return q

    def jacobian_at(self, values: Mapping[str, np.ndarray]) -> np.ndarray:
        """The stacked constraint Jacobian at the configuration ``values`` (by joint
        name), columns in this model's velocity order."""
        loops = constraints_jacobian(self.model, self.constraints, self.configuration(values))
        rows = np.zeros((len(self.mimics), self.model.nv))
        for k, (follower, leader, multiplier) in enumerate(self.mimics):
            for name, coefficient in ((follower, 1.0), (leader, -multiplier)):
                rows[k, self.model.joints[self.model.getJointId(name)].idx_v] += coefficient
        return np.vstack([loops, rows])

    def rank_at(self, values: Mapping[str, np.ndarray]) -> int:
        return rank(self.jacobian_at(values))

    def columns_for(self, model: Any) -> list[int]:
        """For each velocity coordinate of ``model`` (another model of the same joints),
        the column of this model's velocity with the same joint name and offset."""
        mine = {}
        for jid in range(1, self.model.njoints):
            joint = self.model.joints[jid]
            mine[str(self.model.names[jid])] = (int(joint.idx_v), int(joint.nv))
        out = []
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            start, nv = mine[str(model.names[jid])]
            assert nv == joint.nv, str(model.names[jid])
            out.extend(range(start, start + nv))
        return out


def _mimics(urdf: Path) -> list[tuple[str, str, float]]:
    """Each ``<joint>``'s ``<mimic>``: (follower, leader, multiplier, default 1)."""
    import xml.etree.ElementTree as ET

    out = []
    for joint in ET.parse(urdf).getroot().iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None:
            multiplier = float(mimic.get("multiplier", "1"))
            out.append((str(joint.get("name")), str(mimic.get("joint")), multiplier))
    return out


def joint_coordinates(model: Any, q: np.ndarray) -> dict[str, np.ndarray]:
    """Each joint's ``q`` coordinates of ``model`` by name."""
    out = {}
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        out[str(model.names[jid])] = np.asarray(q[joint.idx_q : joint.idx_q + joint.nq])
    return out

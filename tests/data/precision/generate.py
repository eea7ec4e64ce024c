"""Write the closed-to-printed-precision test files of this folder (run from the root:
``python tests/data/precision/generate.py``).

A planar double parallelogram in a tilted plane, as an exporter writes it: three equal
cranks ``j_a``, ``j_b``, ``j_c`` on the base 0.1 m apart, a coupler on crank ``a``'s
end (``j_coupler``), and each of the coupler's two other pins (on cranks ``b`` and
``c``) cut as two point constraints 0.05 m apart along the pin's axis (``3d`` loops in
``robot.yaml``; onshape-to-robot's ``closing_*`` and ``closing_*_z`` convention). Every
joint and cut frame has an orientation of its own, ``R0 Rz(ψ)``, ``R0`` the plane's
tilt; the design is closed at q = 0. Its mobility is 1 (a parallelogram: the second
crank's loop repeats the first's in the plane, and each cut's second point repeats its
first), where four joints and four in-plane equations of a generic planar linkage
would be rigid.

- ``exact.urdf``: every number in full (``repr``): closes exactly at q = 0.
- ``rounded.urdf``: every number printed to 6 significant digits (``%.6g``, as PlaCo's
  exports): the axes are no longer parallel nor the parallelograms exact, so no
  configuration closes exactly (the least-squares residual is about 1e-7 m:
  ``tests/precision_oracle.py``).
- ``gap-1e-06.urdf``, ``gap-0.001.urdf``: ``rounded.urdf`` with the cut frame
  ``cut_b_1z`` moved by that many metres along its pin's axis, out of the plane where
  no joint can take it back.
- ``spherical/exact.urdf``, ``spherical/rounded.urdf``: a spherical 4-bar
  (:func:`spherical_frames`), its cut revolute as two point constraints, in full and to
  6 digits: rounded, its four axes no longer meet in one point, and a spatial 4R loop
  is rigid (mobility 1 only to the file's precision).
- ``spm/exact.urdf``, ``spm/rounded.urdf``: a 3-RRR spherical parallel manipulator
  (:func:`spm_frames`), in full and to 6 digits.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SPACING = 0.1  # m between the cranks' pivots
CRANK = 0.08  # m
ANGLE = 1.1  # rad: the cranks' direction at the design configuration
HEIGHT = 0.05  # m between a cut's two points, along its axis
TILT = (0.3, -0.5, 0.7)  # roll, pitch, yaw of the plane


def rotation(rpy: tuple[float, float, float]) -> np.ndarray:
    """URDF's roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cx, sx, cy, sy, cz, sz = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rpy_from(R: np.ndarray) -> tuple[float, float, float]:
    """The roll-pitch-yaw of a rotation (away from pitch ±π/2)."""
    return (
        math.atan2(R[2, 1], R[2, 2]),
        math.asin(-R[2, 0]),
        math.atan2(R[1, 0], R[0, 0]),
    )


def frames() -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    """Each link's world frame at the design configuration: name -> (parent, R, p)."""
    R0 = rotation(TILT)
    n = R0[:, 2]

    def at(x: float, y: float) -> np.ndarray:
        return R0 @ np.array([x, y, 0.0]) + np.array([0.01, -0.02, 0.03])

    def turned(psi: float) -> np.ndarray:
        return R0 @ rotation((0.0, 0.0, psi))

    end = CRANK * np.array([math.cos(ANGLE), math.sin(ANGLE)])
    out: dict[str, tuple[str, np.ndarray, np.ndarray]] = {
        "base_link": ("", np.eye(3), np.zeros(3))
    }
    for k, (name, psi) in enumerate((("a", 0.37), ("b", -1.21), ("c", 2.03))):
        out[f"crank_{name}"] = ("base_link", turned(psi), at(k * SPACING, 0.0))
    out["coupler"] = ("crank_a", turned(0.81), at(*end))
    for k, name in ((1, "b"), (2, "c")):
        pin = at(k * SPACING + end[0], end[1])
        for side, parent, psi in ((1, "coupler", -0.42 * k), (2, f"crank_{name}", 0.93 * k)):
            out[f"cut_{name}_{side}"] = (parent, turned(psi), pin)
            out[f"cut_{name}_{side}z"] = (parent, turned(psi), pin + HEIGHT * n)
    return out


def _urdf_text(
    robot: str,
    world: dict[str, tuple[str, np.ndarray, np.ndarray]],
    joint_of: dict[str, tuple[str, str]],
    number: str,
    moved: tuple[str, float] = ("", 0.0),
) -> str:
    """A URDF of the links of ``world`` (name -> (parent, R, p) in world coordinates;
    names ``cut_*`` massless frames), each link hung on the joint ``joint_of[name]``
    (joint name, type: revolute about its z axis, or fixed), each number written with the
    format ``number``; ``moved = (link, d)`` moves that link's origin ``d`` metres along
    its own z axis."""

    def fmt(values: tuple[float, ...] | np.ndarray) -> str:
        return " ".join(number % (float(v) + 0.0) for v in values)

    lines = ['<?xml version="1.0"?>', f'<robot name="{robot}">']
    for name in world:
        if name.startswith("cut_"):  # a frame: a massless link on a fixed joint
            lines.append(f'  <link name="{name}"/>')
            continue
        lines.append(
            f'  <link name="{name}"><inertial><mass value="0.1"/>'
            '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>'
        )
    for name, (parent, R, p) in world.items():
        if not parent:
            continue
        Rp, pp = world[parent][1], world[parent][2]
        R_rel, p_rel = Rp.T @ R, Rp.T @ (p - pp)
        if name == moved[0]:
            p_rel = p_rel + moved[1] * R_rel[:, 2]
        joint, kind = joint_of[name]
        lines.append(f'  <joint name="{joint}" type="{kind}">')
        lines.append(f'    <parent link="{parent}"/><child link="{name}"/>')
        lines.append(f'    <origin xyz="{fmt(p_rel)}" rpy="{fmt(rpy_from(R_rel))}"/>')
        if kind == "revolute":
            lines.append('    <axis xyz="0 0 1"/>')
            lines.append('    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>')
        lines.append("  </joint>")
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def urdf(number: str, moved: float = 0.0) -> str:
    """The URDF text, each number written with the format ``number``; ``moved`` metres
    added along the axis of frame ``cut_b_1z``."""
    world = frames()
    joint_of = {
        name: (
            f"j_{name.split('_', 1)[1]}" if name.startswith("crank_") else f"j_{name}",
            "fixed" if name.startswith("cut_") else "revolute",
        )
        for name in world
    }
    return _urdf_text("double_parallelogram", world, joint_of, number, ("cut_b_1z", moved))


SIDECAR = """\
# Each cut revolute of the double parallelogram as two point constraints (generate.py)
closed_loop:
  - [cut_b_1, cut_b_2]
  - [cut_b_1z, cut_b_2z]
  - [cut_c_1, cut_c_2]
  - [cut_c_1z, cut_c_2z]
type: [3d, 3d, 3d, 3d]
name_mot: [j_a]
"""


def _frame(z: np.ndarray, twist: float) -> np.ndarray:
    """A rotation whose z axis is the unit vector ``z``, turned by ``twist`` about it."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return R @ rotation((0.0, 0.0, twist))


def _unit(v: tuple[float, float, float]) -> np.ndarray:
    a = np.array(v)
    return a / np.linalg.norm(a)


CENTRE = np.array([0.05, 0.02, 0.1])  # m: where the spherical 4-bar's four axes meet


def spherical_frames() -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    """A spherical 4-bar (four revolute axes through :data:`CENTRE`): ``j1`` (base,
    axis ``u1``) carries the crank, ``j2`` (``u2``) the coupler, ``j4`` (base, ``u4``)
    the follower; the coupler–follower revolute about ``u3`` is the cut, two points 0.05
    m apart on its axis. Each joint's frame has the axis as z, origin 0.06 m from the
    centre along it."""
    axes = {
        "1": _unit((0.2, -0.3, 1.0)),
        "2": _unit((0.9, 0.1, 0.6)),
        "3": _unit((0.4, 0.8, 0.5)),
        "4": _unit((-0.5, 0.6, 0.7)),
    }

    def on(axis: str, r: float) -> np.ndarray:
        return np.asarray(CENTRE + r * axes[axis])

    out: dict[str, tuple[str, np.ndarray, np.ndarray]] = {
        "base_link": ("", np.eye(3), np.zeros(3))
    }
    out["crank"] = ("base_link", _frame(axes["1"], 0.4), on("1", 0.06))
    out["coupler"] = ("crank", _frame(axes["2"], -0.7), on("2", 0.06))
    out["follower"] = ("base_link", _frame(axes["4"], 1.3), on("4", 0.06))
    for side, parent, twist in ((1, "coupler", 0.2), (2, "follower", -1.1)):
        out[f"cut_{side}"] = (parent, _frame(axes["3"], twist), on("3", 0.06))
        out[f"cut_{side}z"] = (parent, _frame(axes["3"], twist), on("3", 0.06 + HEIGHT))
    return out


SPHERICAL_JOINTS = {"crank": "j1", "coupler": "j2", "follower": "j4"}

SPHERICAL_SIDECAR = """\
# The spherical 4-bar's cut revolute as two point constraints (../generate.py)
closed_loop:
  - [cut_1, cut_2]
  - [cut_1z, cut_2z]
type: [3d, 3d]
name_mot: [j1]
"""


def spherical_urdf(number: str) -> str:
    """The spherical 4-bar's URDF, each number written with the format ``number``."""
    world = spherical_frames()
    joint_of = {
        name: (
            SPHERICAL_JOINTS.get(name, f"j_{name}"),
            "revolute" if name in SPHERICAL_JOINTS else "fixed",
        )
        for name in world
    }
    return _urdf_text("spherical_four_bar", world, joint_of, number)


SPM_AXES = {  # unit axes through CENTRE at the design configuration (generic)
    "m1": (0.1, 0.2, 1.0),
    "m2": (0.9, -0.3, 0.4),
    "m3": (-0.4, 0.9, 0.3),
    "d1": (0.8, 0.5, 0.6),
    "d2": (0.3, -0.9, 0.5),
    "d3": (-0.9, 0.2, 0.6),
    "p1": (0.6, 0.9, -0.1),
    "p2": (0.7, 0.1, -0.6),
    "p3": (-0.2, -0.6, -0.8),
}


def spm_frames() -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    """A spherical parallel manipulator as onshape-to-robot writes the Orbita: three
    legs R R R about axes through :data:`CENTRE` (motor ``m_i`` on the base, ``d_i``,
    platform ``p_i``); leg 1 carries the platform, legs 2 and 3 end on it through a
    point constraint (``3d``) at a point of ``p_i`` 0.07 m from the centre, the cut
    revolute written as a ball. Each link's frame has its joint's axis as z, origin
    0.05 m from the centre along it. Mobility 3 (the platform turns about the centre);
    each 3d loop's three equations have rank 2 (its two axes meet the ball's line to
    the centre), exactly in full and only to the printed precision when rounded."""
    axes = {name: _unit(v) for name, v in SPM_AXES.items()}

    def on(axis: str, r: float) -> np.ndarray:
        return np.asarray(CENTRE + r * axes[axis])

    out: dict[str, tuple[str, np.ndarray, np.ndarray]] = {
        "base_link": ("", np.eye(3), np.zeros(3))
    }
    for i, twist in ((1, 0.3), (2, -0.8), (3, 1.7)):
        out[f"prox{i}"] = ("base_link", _frame(axes[f"m{i}"], twist), on(f"m{i}", 0.05))
        out[f"dist{i}"] = (f"prox{i}", _frame(axes[f"d{i}"], -twist), on(f"d{i}", 0.05))
    out["platform"] = ("dist1", _frame(axes["p1"], 0.5), on("p1", 0.05))
    for i in (2, 3):
        out[f"cut_{i}_1"] = ("platform", _frame(axes[f"p{i}"], 0.1 * i), on(f"p{i}", 0.07))
        out[f"cut_{i}_2"] = (f"dist{i}", _frame(axes[f"p{i}"], -0.2 * i), on(f"p{i}", 0.07))
    return out


SPM_SIDECAR = """\
# The spherical parallel manipulator's legs 2 and 3 end on a ball (../generate.py)
closed_loop:
  - [cut_2_1, cut_2_2]
  - [cut_3_1, cut_3_2]
type: [3d, 3d]
name_mot: [m1, m2, m3]
"""


def spm_urdf(number: str) -> str:
    """The spherical parallel manipulator's URDF, each number written with ``number``."""
    world = spm_frames()
    joint_of = {
        "platform": ("p1", "revolute"),
        **{f"prox{i}": (f"m{i}", "revolute") for i in (1, 2, 3)},
        **{f"dist{i}": (f"d{i}", "revolute") for i in (1, 2, 3)},
        **{name: (f"j_{name}", "fixed") for name in world if name.startswith("cut_")},
    }
    return _urdf_text("spherical_parallel", world, joint_of, number)


def main() -> None:
    (HERE / "exact.urdf").write_text(urdf("%r"), encoding="utf-8")
    (HERE / "rounded.urdf").write_text(urdf("%.6g"), encoding="utf-8")
    for moved in (1e-6, 1e-3):
        (HERE / f"gap-{moved:g}.urdf").write_text(urdf("%.6g", moved), encoding="utf-8")
    (HERE / "robot.yaml").write_text(SIDECAR, encoding="utf-8")
    spherical = HERE / "spherical"
    spherical.mkdir(exist_ok=True)
    (spherical / "exact.urdf").write_text(spherical_urdf("%r"), encoding="utf-8")
    (spherical / "rounded.urdf").write_text(spherical_urdf("%.6g"), encoding="utf-8")
    (spherical / "robot.yaml").write_text(SPHERICAL_SIDECAR, encoding="utf-8")
    spm = HERE / "spm"
    spm.mkdir(exist_ok=True)
    (spm / "exact.urdf").write_text(spm_urdf("%r"), encoding="utf-8")
    (spm / "rounded.urdf").write_text(spm_urdf("%.6g"), encoding="utf-8")
    (spm / "robot.yaml").write_text(SPM_SIDECAR, encoding="utf-8")


if __name__ == "__main__":
    main()

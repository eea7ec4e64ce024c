"""The McGill SMG (Sec. V.C) at its special poses, against computations made here by hand.

- The forearms-vertical family (issue #24, item 6): where both legs' forearms t_i2 are
  vertical, every normal m_i = u_i x t_i2 and m3 = (C_1 - C_2) x z is horizontal, so
  Eq. (18), (m1 x m2) . m3, vanishes (Fig. 2 (ii): the planes (abc), (dfe), (beh) are
  vertical and meet the plane at infinity in its vertical point). Closed form, from the
  geometry of tests/data/mcgill-smg-parametric.yaml: with the elbow E_i = C_i + L2 z
  above the platform pivot, |E_i - P_i| = L1 gives both pivots at the horizontal
  distance rho(z) = sqrt(L1^2 - (z + L2 - h0)^2) from their base axes; with
  C_1,2 = p -+ c (cos rz, sin rz, 0) and B_1,2 = -+ (b, 0, 0), g = (c cos rz - b, c sin rz),
  that is p . g = 0 and |p|^2 + |g|^2 = rho^2 (p horizontal):
  p = sqrt(rho^2 - |g|^2) (g_y, -g_x) / |g| (the branch with y > 0, the home side).
- A continuum of assemblies (item 5): a platform pivot C_1 on the axis of R1b lets leg 1
  turn about that axis with the platform fixed.

The oracle is Eq. (32) written from the geometry, not from gcasing's wrenches: F_i1 along
u_i and F_i2 along t_i2, both through C_i, and two horizontal couples, rows normalised
as docs/conventions.md says (unit directions, moments about the platform point over the
length scale).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gcasing.engine.scan import BatchEvaluator
from gcasing.io.poses import grid_from_ranges
from gcasing.io.report import json_safe
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.loader import expand, load
from gcasing.model.robot import Robot
from gcasing.verdict.analysis import Analyzer
from gcasing.verdict.continua import free_motions
from gcasing.wrenches import evaluate

ROOT = Path(__file__).resolve().parent.parent
PARAMETRIC = ROOT / "tests" / "data" / "mcgill-smg-parametric.yaml"
EXPLICIT = ROOT / "robots" / "mcgill-smg.yaml"
Z = np.array([0.0, 0.0, 1.0])


def random_smg(rng: np.random.Generator) -> dict[str, float]:
    """Generic dimensions of the parametric SMG (metres), its home near the file's."""
    return {
        "b": rng.uniform(0.16, 0.24),
        "c": rng.uniform(0.03, 0.08),
        "h0": rng.uniform(0.12, 0.18),
        "L1": rng.uniform(0.28, 0.33),
        "L2": rng.uniform(0.28, 0.33),
        "hx": rng.uniform(-0.02, 0.02),
        "hy": rng.uniform(0.28, 0.32),
        "hz": rng.uniform(0.08, 0.12),
    }


DEFAULTS = {"b": 0.2, "c": 0.05, "h0": 0.15, "L1": 0.3, "L2": 0.3}


def rz_matrix(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def pivots(d: dict[str, float], p: np.ndarray, rz: float) -> list[np.ndarray]:
    """C_1, C_2: the platform points (-c, 0, 0), (c, 0, 0) at the pose."""
    return [p + rz_matrix(rz) @ np.array([sign * d["c"], 0.0, 0.0]) for sign in (-1.0, 1.0)]


def forearms(d: dict[str, float], p: np.ndarray, rz: float) -> list[tuple[np.ndarray, ...]]:
    """Per leg (u_i, unit t_i2, C_i): the leg plane's normal and the forearm, elbow up
    (the elbow on the side of the line P_i C_i where n_i . z > 0, as the file builds it)."""
    out = []
    for sign, C in zip((-1.0, 1.0), pivots(d, p, rz), strict=True):
        B = np.array([sign * d["b"], 0.0, 0.0])
        P = B + d["h0"] * Z
        v = np.array([C[0] - B[0], C[1] - B[1], 0.0])
        v /= np.linalg.norm(v)
        u = np.cross(Z, v)
        dv = C - P
        a = (d["L1"] ** 2 - d["L2"] ** 2 + dv @ dv) / (2 * np.linalg.norm(dv))
        n = np.cross(dv, u)
        n /= np.linalg.norm(n)
        E = P + a * dv / np.linalg.norm(dv) + np.sqrt(d["L1"] ** 2 - a**2) * n
        t2 = (C - E) / np.linalg.norm(C - E)
        out.append((u, t2, C))
    return out


def oracle(d: dict[str, float], p: np.ndarray, rz: float, scale: float) -> tuple[float, float]:
    """|det| and sigma_min/sigma_max of Eq. (32) built from the geometry."""
    rows = []
    for u, t2, C in forearms(d, p, rz):
        r = (C - p) / scale
        rows += [np.r_[u, np.cross(r, u)], np.r_[t2, np.cross(r, t2)]]
    rows += [np.r_[0, 0, 0, 1.0, 0, 0], np.r_[0, 0, 0, 0, 1.0, 0]]
    matrix = np.array(rows)
    sigma = np.linalg.svd(matrix, compute_uv=False)
    return abs(float(np.linalg.det(matrix))), float(sigma[-1] / sigma[0])


def family_point(d: dict[str, float], rz: float, z: float) -> np.ndarray:
    """The platform point on the forearms-vertical family at (rz, z) (module docstring)."""
    rho2 = d["L1"] ** 2 - (z + d["L2"] - d["h0"]) ** 2
    g = np.array([d["c"] * np.cos(rz) - d["b"], d["c"] * np.sin(rz), 0.0])
    reach = rho2 - g @ g
    assert reach > 0, (d, rz, z)
    return np.sqrt(reach) * np.array([g[1], -g[0], 0.0]) / np.linalg.norm(g) + z * Z


def task(p: np.ndarray, rz: float) -> dict[str, float]:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2]), "rz": rz}


def robots(count: int, seed: int) -> list[tuple[dict[str, float], Robot]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        d = random_smg(rng)
        out.append((d, load(PARAMETRIC, overrides=d)))
    return out


def test_the_parametric_smg_is_the_robots_file_at_its_defaults() -> None:
    written, explicit = expand(PARAMETRIC), expand(EXPLICIT)
    assert written["home"] == explicit["home"] and written["task"] == explicit["task"]
    for one, other in zip(written["legs"], explicit["legs"], strict=True):
        assert one["attachment"] == other["attachment"]
        for a, b in zip(one["joints"], other["joints"], strict=True):
            assert (a["name"], a["type"], a.get("actuated")) == (
                b["name"],
                b["type"],
                b.get("actuated"),
            )
            for key in ("point", "axis", "link"):
                if key in b:
                    np.testing.assert_allclose(a[key], b[key], atol=1e-9)


# --- item 6: the forearms-vertical family ----------------------------------------------


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_forearms_vertical_family_is_class_two_where_eq18_vanishes(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    for d, robot in robots(2, seed):
        analyzer = Analyzer(robot)
        scale = robot.length_scale
        for _ in range(2):
            rz, z = rng.uniform(-0.3, 0.3), d["hz"] - 0.1 + rng.uniform(-0.03, 0.03)
            root = family_point(d, rz, z)
            for _, t2, _ in forearms(d, root, rz):  # the family: both forearms vertical
                assert np.linalg.norm(np.cross(t2, Z)) < 1e-12
            result = analyzer.at_task(task(root, rz))
            assert result.kind == "actuation", result.reason
            assert result.klass == "II"
            conditions = result.conditions()
            # The paper's pairing: Eq. (18) vanishes (Fig. 2 (ii)), no plane degenerates.
            assert abs(conditions["planes"][1]) < 1e-9
            assert conditions["degenerate_plane"][1] > 1e-2
            assert "Fig. 2 (ii)" in result.case
            assert result.det is not None and abs(result.det) < 1e-10
            assert oracle(d, root, rz, scale)[0] < 1e-12
            # Off the family by d along the platform point's horizontal direction.
            out = np.array([root[0], root[1], 0.0]) / np.linalg.norm(root[:2])
            for distance in (1e-6, 1e-3):
                p = root + distance * out
                near = analyzer.at_task(task(p, rz))
                det, sigma = oracle(d, p, rz, scale)
                assert near.klass == "II", near.reason
                assert near.det is not None and near.sigma_ratio is not None
                assert abs(near.det) == pytest.approx(det, rel=1e-6, abs=1e-12)
                assert near.sigma_ratio == pytest.approx(sigma, rel=1e-6, abs=1e-12)
                planes, degenerate = (
                    near.conditions()["planes"],
                    near.conditions()["degenerate_plane"],
                )
                assert 0 < abs(planes[1]) < 1e3 * distance and degenerate[1] > 1e-2


def test_scan_across_the_forearms_vertical_family_agrees_with_the_oracle() -> None:
    # Scans through a root of the family, a grid line (batch rows, per-pose ones near the
    # root) and a pose list down to 1e-6 off it: every row class II, det as Eq. (32)'s.
    robot = load(EXPLICIT)
    evaluator = BatchEvaluator(robot)
    rz = 0.1
    root = family_point(DEFAULTS, rz, 0.0).tolist()
    ranges = [
        f"x={root[0]!r}:{root[0]!r}:1",
        f"y={root[1] - 0.02!r}:{root[1] + 0.02!r}:9",
        "z=0:0:1",
        f"rz={rz!r}:{rz!r}:1",
    ]
    rows = evaluator.evaluate_grid(grid_from_ranges(ranges, robot))
    offsets = (-1e-3, -1e-6, 0.0, 1e-6, 1e-3)
    poses = [task(np.array(root) + np.array([0.0, y, 0.0]), rz) for y in offsets]
    rows += evaluator.evaluate_list(poses).rows()
    assert len(rows) == 9 + len(offsets)
    for row in rows:
        p = np.array([row.task["x"], row.task["y"], row.task["z"]])
        det, _ = oracle(DEFAULTS, p, rz, robot.length_scale)
        assert row.klass == "II" and row.det is not None
        assert abs(row.det) == pytest.approx(det, rel=1e-6, abs=1e-12)


# --- item 5: a continuum of assemblies --------------------------------------------------


def coaxial_point(d: dict[str, float], rz: float, z: float) -> np.ndarray:
    """The platform point with C_1 on the axis of R1b: p + Rz(rz) (-c, 0, 0) = (-b, 0, z)."""
    return np.array([-d["b"] + d["c"] * np.cos(rz), d["c"] * np.sin(rz), z])


def test_a_platform_pivot_on_its_base_axis_is_a_continuum_of_assemblies() -> None:
    rng = np.random.default_rng(7)
    for d, robot in [(DEFAULTS, load(EXPLICIT)), *robots(2, 8)]:
        analyzer = Analyzer(robot)
        kinematics = analyzer.kinematics
        # C_1 on the axis: the leg reaches it when |z - h0| lies between |L1 - L2| and L1 + L2.
        rz, z = rng.uniform(-0.3, 0.3), d["h0"] - rng.uniform(0.08, 0.14)
        p = coaxial_point(d, rz, z)
        result = analyzer.at_task(task(p, rz))
        assert result.kind == "leg" and result.klass == "II", result.reason
        assert result.verdict is not None and result.assembly is not None
        (motion,) = result.verdict.free_motions
        assert (motion.leg, motion.joints, motion.axis_joint) == ("leg1", ("R1b", "R1p"), "R1b")
        assert "leg1 turns freely about the axis of R1b (its platform pivot is on that axis)" in (
            motion.words
        )
        assert result.det is None and np.isnan(result.verdict.sigma_ratio)
        record = json_safe(result.to_dict())
        assert record["det"] is None and record["sigma_ratio"] is None
        assert record["conditions"] == {} and record["free_motions"][0]["joints"] == ["R1b", "R1p"]
        assert "not functions of the pose" in record["reason"]
        assert record["assembly"] is None  # each member its own (0.4, 1.3 rad: "other")
        assert result.case.startswith("a continuum of assemblies: leg1 turns freely")
        # The family exhibited: R1b turned by several angles (the other actuators kept),
        # re-closed by forward kinematics: the platform does not move, R1p turns back,
        # and each member is the same verdict while its det (one member's) is not.
        start = result.assembly
        actuators = {name: start.joint_values[name][0] for name in ("R1b", "Pa11", "R2b", "Pa21")}
        dets = []
        for angle in (0.4, 1.3, 2.6):
            moved = kinematics.assemble_actuators(
                {**actuators, "R1b": actuators["R1b"] + angle}, start=start
            )
            assert moved.ok, moved.message
            np.testing.assert_allclose(moved.pose, start.pose, atol=1e-9)
            turned = moved.joint_values["R1p"][0] - start.joint_values["R1p"][0]
            assert np.cos(turned + angle) == pytest.approx(1.0, abs=1e-9)
            member = analyzer.result_of(result.task, moved, None)
            assert member.kind == "leg" and member.det is None
            assert member.to_dict()["assembly"] is None and member.verdict is not None
            assert [m.words for m in member.verdict.free_motions] == [motion.words]
            raw = evaluate(robot, moved, structure=analyzer.structure)  # this member
            assert raw.det is not None
            dets.append(raw.det)
        assert max(dets) - min(dets) > 1e-3, dets
        # Off the axis the pose has one assembly: regular, its det a number.
        for distance in (1e-6, 1e-3):
            off = analyzer.at_task(task(p + np.array([0.0, distance, 0.0]), rz))
            assert off.kind == "none" and off.det is not None, off.reason
            assert off.verdict is not None and off.verdict.free_motions == ()


def test_idle_rod_spins_and_a_fold_of_a_leg_are_no_continuum() -> None:
    # The Delta-linear's SS rods spin idly at every pose (structural, not a continuum);
    # with its rods horizontal (x = -0.1) leg 1 has a leg singularity whose extra motion
    # is infinitesimal only (the rods' reach is a fold): no finite family either.
    robot = load(ROOT / "robots" / "delta-linear.yaml")
    analyzer = Analyzer(robot, tol=1e-6)
    kinematics = analyzer.kinematics
    home = kinematics.assemble(robot.home_task())
    assert free_motions(kinematics, home, 1e-9) == ()
    previous = None
    for x in np.linspace(0.0, -0.1, 11):
        previous = analyzer.at_task({"x": x, "y": 0.0, "z": 0.0}, previous)
    assert previous is not None and previous.verdict is not None
    assert previous.kind == "leg", previous.reason
    assert previous.verdict.free_motions == () and previous.det is not None
    # The same robot's other files: no continuum at home.
    for name in ("verne", "3-upu", "orthoglide", "mcgill-smg", "gough-stewart"):
        other = Kinematics(load(ROOT / "robots" / f"{name}.yaml"))
        assembly = other.assemble(other.robot.home_task())
        assert free_motions(other, assembly, 1e-9) == (), name

"""Wrenches, verdicts and classes: every result against an independent computation.

- the screw verdict against the closure-Jacobian rank (gcasing.verdict.closure), on every robot
  across its workspace and at singular poses found by a 1-D root search;
- each class condition against the determinant of the very rows it is computed from;
- the superbracket of the twelve GCA points against the Plücker determinant;
- the paper's Section V results on the files in robots/;
- invariance of the verdict under a rigid motion of the whole robot and a change of units.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gcasing.classify import Classification, classify
from gcasing.kinematics.assembled import Assembly
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.loader import load
from gcasing.screws import line_from_points, reciprocal_product
from gcasing.verdict.closure import closure_check
from gcasing.verdict.gca import bracket, superbracket
from gcasing.verdict.results import Verdict
from gcasing.wrenches import evaluate
from tests.pathsearch import Evaluated, find_root
from tests.randomgeom import random_rotation
from tests.robotfiles import (
    ROBOT_FILES,
    ROBOT_IDS,
    has_urdf_legs,
    load_description,
    moved_description,
    read_description,
    scaled_description,
)
from tests.test_kinematics import workspace_path

ROBOTS = Path(__file__).resolve().parent.parent / "robots"
EXPECTED_CLASS = {
    "3-upu": ("I", ()),
    "delta-linear": ("I", ("III",)),
    "mcgill-smg": ("II", ()),
    "verne": ("III", ()),
    "orthoglide": ("I", ()),
    "3-rps": ("general", ()),
    "3-prs": ("general", ()),
    "gough-stewart": ("general", ()),
    "solo12-stance": ("general", ()),
}


def along_path(kinematics: Kinematics) -> list[tuple[Assembly, Verdict, Classification]]:
    robot = kinematics.robot
    out = []
    previous_assembly, previous_verdict = None, None
    for task in workspace_path(robot, steps=5):
        assembly = kinematics.assemble(task, start=previous_assembly)
        assert assembly.ok
        verdict = evaluate(robot, assembly, previous=previous_verdict)
        out.append((assembly, verdict, classify(robot, verdict)))
        previous_assembly, previous_verdict = assembly, verdict
    return out


@pytest.fixture(scope="module", params=ROBOT_FILES, ids=ROBOT_IDS)
def evaluated(request: pytest.FixtureRequest) -> tuple[Kinematics, list[Any]]:
    kinematics = Kinematics(load(request.param))
    return kinematics, along_path(kinematics)


# --- verdicts ---------------------------------------------------------------------------


def test_screw_verdict_agrees_with_closure_jacobian_across_the_workspace(evaluated) -> None:  # type: ignore[no-untyped-def]
    kinematics, poses = evaluated
    for assembly, verdict, _ in poses:
        check = closure_check(kinematics, assembly)
        assert verdict.kind == check.kind, (verdict.reason, check)
        assert verdict.kind == "none"  # the sampled paths stay away from singularities


def test_rows_are_unit_lines_and_reciprocal_to_the_joints_they_should_be(evaluated) -> None:  # type: ignore[no-untyped-def]
    kinematics, poses = evaluated
    assembly, verdict, _ = poses[0]
    robot = kinematics.robot
    twists = {j.joint: j.screws for c in assembly.chains for j in c.joints}
    chains_of_leg = {
        leg.name: [c for c in assembly.chains if c.leg == leg.name] for leg in robot.legs
    }
    for w in verdict.rows:
        if w.type == "force":
            assert np.linalg.norm(w.direction) == pytest.approx(1.0)
            assert w.point is not None
            np.testing.assert_allclose(
                w.screw, np.r_[w.direction, np.cross(w.point, w.direction)], atol=1e-12
            )
        if w.type == "couple":
            np.testing.assert_allclose(w.screw[:3], 0.0)
        leg_twists = [j for c in chains_of_leg[w.leg] for j in c.joints]
        if w.role == "constraint" and len(chains_of_leg[w.leg]) == 1:
            for j in leg_twists:
                for t in j.screws:
                    assert abs(reciprocal_product(w.screw, t)) < 1e-9 * robot.length_scale, j.joint
        if w.role == "actuation":
            for j in leg_twists:
                if j.actuated and j.joint != w.joint:
                    for t in j.screws:
                        assert abs(reciprocal_product(w.screw, t)) < 1e-9 * robot.length_scale
            own = twists[w.joint][0]
            assert reciprocal_product(w.screw, own) > 0


def test_verdict_renders_to_json(evaluated) -> None:  # type: ignore[no-untyped-def]
    _, poses = evaluated
    _, verdict, classification = poses[0]
    document = json.loads(json.dumps({**verdict.to_dict(), **classification.to_dict()}))
    assert document["kind"] == "none"
    assert {line["type"] for line in document["lines"]} <= {"force", "couple", "screw"}
    assert all("point" in line for line in document["lines"] if line["type"] == "force")
    assert document["class"] == classification.klass


def test_class_of_every_reference_robot(evaluated) -> None:  # type: ignore[no-untyped-def]
    kinematics, poses = evaluated
    name = Path(kinematics.robot.path or "").stem
    expected, equivalent = EXPECTED_CLASS[name]
    for _, _, classification in poses:
        assert classification.klass == expected
        assert classification.equivalent_classes == equivalent


# --- class identities -------------------------------------------------------------------


def test_class_conditions_are_exact_factorisations_of_the_determinant(evaluated) -> None:  # type: ignore[no-untyped-def]
    _, poses = evaluated
    for _, verdict, classification in poses:
        for rep in classification.representations:
            if rep.klass == "general":
                continue
            det = float(np.linalg.det(rep.matrix))
            c = rep.conditions
            if rep.klass == "I":
                expected = c["actuation"].value * c["constraint"].value  # Eqs. (14)-(15)
            elif rep.klass == "II":
                expected = c["planes"].value  # Eq. (18)
            else:
                expected = -c["eq27"].value  # Eqs. (26)-(27)
            assert det == pytest.approx(expected, rel=1e-9, abs=1e-14)
            # The representation spans the same wrench system as the verdict's rows.
            stacked = np.vstack([rep.matrix, [w.screw for w in verdict.rows]])
            assert np.linalg.matrix_rank(stacked, tol=1e-8) == np.linalg.matrix_rank(
                rep.matrix, tol=1e-8
            )


def test_superbracket_of_the_gca_points_matches_the_plucker_determinant(evaluated) -> None:  # type: ignore[no-untyped-def]
    _, poses = evaluated
    for _, _, classification in poses:
        for rep in classification.representations:
            if rep.klass == "general":
                continue
            points = rep.points
            lines = np.array(
                [line_from_points(points[2 * k], points[2 * k + 1]) for k in range(6)]
            )
            assert rep.superbracket == pytest.approx(-np.linalg.det(lines), rel=1e-9, abs=1e-14)
            if rep.klass == "I":
                a, b, c, d, e, f, g, h, _, i, _, _ = points
                eq14 = bracket(a, b, d, f) * bracket(c, g, h, i) * bracket(e, g, h, i)
                assert rep.superbracket == pytest.approx(eq14, rel=1e-9, abs=1e-14)
            if rep.klass == "III":
                assert rep.superbracket == pytest.approx(rep.conditions["eq27"].value, rel=1e-9)
            assert superbracket(points) == rep.superbracket
            assert all(1 <= k <= 24 for k, _ in rep.vanishing)


# --- Section V on the reference robots --------------------------------------------------


def condition(name: str):  # type: ignore[no-untyped-def]
    def measure(verdict: Verdict, classification: Classification) -> float:
        conditions = classification.conditions()
        return conditions[name].value if name in conditions else float("nan")

    return measure


def actuation_triple(verdict: Verdict, _: Classification) -> float:
    s = [w.direction for w in verdict.rows if w.role == "actuation"]
    return float(np.cross(s[0], s[1]) @ s[2])


def check_singular(kinematics: Kinematics, found: Evaluated, kind: str) -> None:
    check = closure_check(kinematics, found.assembly)
    assert found.verdict.kind == kind, found.verdict.reason
    assert check.kind == kind, check
    if kind in ("actuation", "constraint"):
        assert found.verdict.uncontrolled
        for twist in found.verdict.uncontrolled:
            for w in found.verdict.rows:
                assert abs(reciprocal_product(w.screw, twist.screw)) < 1e-6


def test_3upu_constraint_singularity_is_where_the_class_one_conditions_vanish() -> None:
    # Sec. V.A: n_i is normal to both axes of the base U, here along the leg, so both
    # conditions vanish together when the legs become coplanar (platform in the base plane).
    kinematics = Kinematics(load(ROBOTS / "3-upu.yaml"))
    found = find_root(
        kinematics, lambda s: {"x": 0.02, "y": -0.01, "z": 0.35 - 0.47 * s}, actuation_triple
    )
    assert abs(found.assembly.pose[2]) < 1e-9
    check_singular(kinematics, found, "constraint")
    # The platform may turn about a vertical axis and translate vertically (Fig. 1 (b), (e)).
    words = [t.words for t in found.verdict.uncontrolled]
    assert any(w.startswith("translation along (0, 0, ") for w in words), words
    assert any(w.startswith("rotation about") for w in words), words


def test_3upu_singular_exactly_when_a_condition_vanishes() -> None:
    kinematics = Kinematics(load(ROBOTS / "3-upu.yaml"))
    robot = kinematics.robot
    rng = np.random.default_rng(3)
    for _ in range(8):
        task = {
            "x": rng.uniform(-0.1, 0.1),
            "y": rng.uniform(-0.1, 0.1),
            "z": rng.uniform(0.1, 0.5),
        }
        verdict = evaluate(robot, kinematics.assemble(task))
        conditions = classify(robot, verdict).conditions()
        vanishing = (
            min(abs(conditions["actuation"].unit), abs(conditions["constraint"].unit)) < 1e-9
        )
        assert (verdict.kind != "none") == vanishing


def test_delta_linear_class_one_and_class_three_views_agree_eq31() -> None:
    kinematics = Kinematics(load(ROBOTS / "delta-linear.yaml"))
    for _, verdict, classification in along_path(kinematics):
        one, three = classification.representations
        assert (one.klass, three.klass) == ("I", "III")
        c = one.conditions
        eq31 = c["actuation"].value * c["constraint"].value  # Eq. (31)
        # Same wrench system in two bases: the determinants differ by a non-zero factor
        # (each parallelogram's rod spacing), and both are non-zero together.
        assert eq31 != 0 and three.conditions["eq27"].value != 0
        assert verdict.kind == "none"
        assert np.linalg.det(one.matrix) == pytest.approx(eq31, rel=1e-9)


def test_delta_linear_leg_singularity_at_horizontal_rods() -> None:
    # Rail 1 stands at radius R = 0.25, its rods reach the platform at radius r = 0.05 and
    # are L = 0.30 long: at x = (R - r) - L = -0.1 they are horizontal, normal to the
    # carriage's motion, so the actuator of leg 1 transmits nothing (a leg singularity).
    kinematics = Kinematics(load(ROBOTS / "delta-linear.yaml"))
    previous = None
    for x in np.linspace(0.0, -0.1, 11):
        previous = kinematics.assemble({"x": x, "y": 0.0, "z": 0.0}, start=previous)
        assert previous.ok, previous.message
    # The boundary is a square-root singularity: floating point leaves the rods 1e-8 off
    # horizontal, so both methods are asked with the same looser tolerance.
    verdict = evaluate(kinematics.robot, previous, tol=1e-6)
    assert verdict.kind == "leg", verdict.reason
    assert "leg1" in verdict.reason
    assert closure_check(kinematics, previous, tol=1e-6).kind == "leg"


def test_mcgill_smg_singular_where_eq18_vanishes() -> None:
    kinematics = Kinematics(load(ROBOTS / "mcgill-smg.yaml"))
    found = find_root(
        kinematics, lambda s: {"x": 0.3 * s, "y": 0.3, "z": 0.1, "rz": 0.0}, condition("planes")
    )
    assert found.classification.klass == "II"
    check_singular(kinematics, found, "actuation")
    assert "Fig. 2 (ii)" in found.classification.case()


def test_mcgill_smg_fig7_parallel_force_planes() -> None:
    # With x = 0 the legs are mirror images; when the forearms (the lines of F_i2) turn
    # horizontal both force planes are horizontal, m1 || m2 and Eq. (18) vanishes (Fig. 7).
    kinematics = Kinematics(load(ROBOTS / "mcgill-smg.yaml"))

    def forearm_slope(verdict: Verdict, _: Classification) -> float:
        forces = [w for w in verdict.rows if w.role == "actuation" and w.leg == "leg1"]
        return float(forces[1].direction[2])

    found = find_root(
        kinematics, lambda s: {"x": 0.0, "y": 0.3, "z": 0.1 + 0.4 * s, "rz": 0.0}, forearm_slope
    )
    check_singular(kinematics, found, "actuation")
    assert "m1 and m2 are parallel (Fig. 7)" in found.classification.case()
    assert [t.words for t in found.verdict.uncontrolled] == ["translation along (0, 0, 1)"]


def test_3upu_singular_case_in_words() -> None:
    kinematics = Kinematics(load(ROBOTS / "3-upu.yaml"))
    found = find_root(
        kinematics, lambda s: {"x": 0.02, "y": -0.01, "z": 0.35 - 0.47 * s}, actuation_triple
    )
    assert found.classification.klass == "I"
    case = found.classification.case()
    assert "Fig. 1 (b)" in case and "Fig. 1 (e)" in case


def test_gough_stewart_fichter_singularity() -> None:
    # Fichter (1986): the 6-6 platform with paired joints is singular when it turns by
    # 90 degrees about the vertical; the uncontrolled motion is a screw about the vertical.
    kinematics = Kinematics(load(ROBOTS / "gough-stewart.yaml"))
    found = find_root(
        kinematics, lambda s: {"rz": 1.2 * np.pi / 2 * s}, lambda v, _: float(v.det or 0.0)
    )
    assert found.assembly.pose[5] == pytest.approx(np.pi / 2, abs=1e-9)
    check_singular(kinematics, found, "actuation")
    (twist,) = found.verdict.uncontrolled
    np.testing.assert_allclose(np.abs(twist.direction), [0, 0, 1], atol=1e-9)


def test_solo12_stance_is_redundantly_actuated() -> None:
    robot = load(ROBOTS / "solo12-stance.yaml")
    kinematics = Kinematics(robot)
    verdict = evaluate(robot, kinematics.assemble(robot.home_task()))
    assert len(verdict.rows) == 12 and verdict.det is None
    assert verdict.rank == 6 and verdict.kind == "none"
    assert closure_check(kinematics, kinematics.assemble(robot.home_task())).kind == "none"


@pytest.mark.parametrize("path", ROBOT_FILES, ids=ROBOT_IDS)
def test_verdict_is_invariant_under_rigid_motion_and_units(path: Path) -> None:
    data = read_description(path)
    robot = load(path)
    task = workspace_path(robot)[2]
    base = evaluate(robot, Kinematics(robot).assemble(task))
    base_class = classify(robot, base)
    variants = []
    rng = np.random.default_rng(5)
    if set(robot.task) == {"x", "y", "z"}:
        R, t = random_rotation(rng), rng.normal(size=3) * robot.length_scale
        moved = load_description(moved_description(data, R, t), path)
        position = R @ np.array([task["x"], task["y"], task["z"]]) + t
        variants.append((moved, dict(zip(("x", "y", "z"), position, strict=True))))
    if not has_urdf_legs(data):
        in_mm = load_description(scaled_description(data, 1000.0, "mm"), path)
        variants.append(
            (in_mm, {n: v * 1000.0 if n in ("x", "y", "z") else v for n, v in task.items()})
        )
    assert variants or robot.name.startswith("Solo")
    for other, other_task in variants:
        verdict = evaluate(other, Kinematics(other).assemble(other_task))
        classification = classify(other, verdict)
        assert verdict.kind == base.kind
        assert classification.klass == base_class.klass
        assert verdict.sigma_ratio == pytest.approx(base.sigma_ratio, rel=1e-7)
        if base.det is not None:
            assert abs(verdict.det or 0.0) == pytest.approx(abs(base.det), rel=1e-7)
        for name, c in base_class.conditions().items():
            assert abs(classification.conditions()[name].unit) == pytest.approx(
                abs(c.unit), rel=1e-6, abs=1e-12
            )


def test_singular_verdict_is_invariant_under_rigid_motion_and_units() -> None:
    # The 3-UPU's constraint singularity (legs in the base plane), moved and in millimetres.
    path = ROBOTS / "3-upu.yaml"
    data = read_description(path)
    rng = np.random.default_rng(8)
    R, t = random_rotation(rng), rng.normal(size=3) * 0.3
    cases = [
        (load(path), np.array([0.02, -0.01, 0.0])),
        (load_description(moved_description(data, R, t), path), R @ [0.02, -0.01, 0.0] + t),
        (load_description(scaled_description(data, 1000.0, "mm"), path), np.array([20, -10, 0])),
    ]
    for robot, position in cases:
        kinematics = Kinematics(robot)
        assembly = kinematics.assemble(dict(zip(("x", "y", "z"), position, strict=True)))
        verdict = evaluate(robot, assembly)
        assert verdict.kind == "constraint", (robot.units, verdict.reason)
        assert closure_check(kinematics, assembly).kind == "constraint"
        assert classify(robot, verdict).klass == "I"


def test_verne_actuation_singularity_where_eq27_vanishes() -> None:
    # robots/verne.yaml: moving from home along +y, Eq. (27) changes sign at y ~ 0.1430
    # (seen along x the six rods become parallel), with every leg regular there.
    kinematics = Kinematics(load(ROBOTS / "verne.yaml"))
    found = find_root(kinematics, lambda s: {"x": 0.0, "y": 0.25 * s, "z": 0.0}, condition("eq27"))
    assert found.assembly.pose[1] == pytest.approx(0.143027256, abs=1e-6)
    assert found.classification.klass == "III"
    check_singular(kinematics, found, "actuation")
    assert "Fig. 3 (vi)" in found.classification.case()

"""The accuracy model of an assembly and of its verdict, singular-root refinement and
working modes (docs/conventions.md, "Accuracy of a verdict").

The 3-UPU of ``robots/3-upu.yaml`` (base radius a = 0.3, platform radius b = 0.15) is
constraint-singular on the cylinder x² + y² = 4 (a − b)² at every height: there its
translational assembly (platform parallel to the base) is a double root of the closure
equations with the task coordinates given, where Newton converges only linearly.
These tests are of the numeric solve, so the 3-UPU is loaded without its declared
``motion: translational`` (its rotations are then unknowns; declared, the closed-form
legs give the cylinder's poses as regular roots, tests/test_legs.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from gcasing.kinematics.assembly import Kinematics
from gcasing.verdict.analysis import Analyzer
from gcasing.verdict.closure import closure_check
from gcasing.wrenches import SIGMA_SENSITIVITY, evaluate
from tests.robotfiles import ROBOTS_DIR, load_undeclared

UPU = ROBOTS_DIR / "3-upu.yaml"
RADIUS = 2 * (0.3 - 0.15)  # 4 (a - b)^2 = RADIUS^2


def on_cylinder(theta: float, z: float, offset: float = 0.0) -> dict[str, float]:
    r = RADIUS + offset
    return {"x": r * np.cos(theta), "y": r * np.sin(theta), "z": z}


@pytest.fixture(scope="module")
def kinematics() -> Kinematics:
    return Kinematics(load_undeclared(UPU))


def test_a_regular_assembly_is_polished_to_rounding(kinematics: Kinematics) -> None:
    assembly = kinematics.assemble({"x": 0.02, "y": -0.01, "z": 0.3})
    assert assembly.ok and assembly.refinement == "newton"
    # Newton's error at a regular root: the residual over the smallest singular value.
    assert assembly.accuracy < 1e-13
    assert np.max(np.abs(assembly.pose[3:])) < 1e-14  # the translational working mode


def test_on_the_cylinder_the_assembly_is_refined_to_a_singular_root(
    kinematics: Kinematics,
) -> None:
    rng = np.random.default_rng(7)
    for theta, z in zip(rng.uniform(0, 2 * np.pi, 5), rng.uniform(0.1, 0.5, 5), strict=True):
        assembly = kinematics.assemble(on_cylinder(theta, z))
        assert assembly.ok, assembly.message
        assert assembly.refinement == "singular root", (theta, z)
        assert assembly.nullity == 1
        # Unrefined, the platform stays turned by ~sqrt(eps) (3e-7 rad before this fix);
        # the singular root puts it back to the translational mode, to the rounding of the
        # 12-digit description.
        assert np.max(np.abs(assembly.pose[3:])) < 1e-11
        assert assembly.accuracy < 1e-10
        verdict = evaluate(kinematics.robot, assembly)
        assert verdict.kind == "constraint" and not verdict.within_accuracy
        assert verdict.det is not None and abs(verdict.det) < 1e-10
        assert len(verdict.rows) == 6
        assert verdict.accuracy == pytest.approx(SIGMA_SENSITIVITY * assembly.accuracy)
        # The independent closure-Jacobian rank test at the refined assembly.
        assert closure_check(kinematics, assembly).kind == "constraint"


def test_newton_alone_stalls_at_a_double_root_and_the_refinement_does_not(
    kinematics: Kinematics,
) -> None:
    # Start 3e-8 rad off the singular root: Newton steps on the closure alone converge
    # linearly and stop at ~sqrt(eps) (the drift of the old solver); the augmented
    # system brings the platform back to the translational mode.
    assembly = kinematics.assemble(on_cylinder(1.0, 0.2))
    free_pose = [3, 4, 5]
    columns = list(range(kinematics.n_coordinates))
    step = np.r_[np.zeros(len(columns)), 3e-8, -3e-8, 1e-8]
    start = kinematics._moved(assembly.q, assembly.pose, step, free_pose, columns)
    _, polished, _, _ = kinematics._newton_polish(*start, free_pose, columns)
    assert 1e-9 < np.max(np.abs(polished[3:])) < 1e-7
    _, pose, accuracy, nullity, refinement, _ = kinematics._refine(*start, free_pose, columns, [])
    assert (nullity, refinement) == (1, "singular root")
    assert np.max(np.abs(pose[3:])) < 1e-11 and accuracy < 1e-10


@pytest.mark.parametrize("offset", [1e-3, 1e-4, 1e-5, 1e-6])
def test_off_the_cylinder_the_pose_is_regular_with_sigma_proportional(
    kinematics: Kinematics, offset: float
) -> None:
    sigmas = []
    for sign in (1, -1):
        assembly = kinematics.assemble(on_cylinder(1.0, 0.2, sign * offset))
        verdict = evaluate(kinematics.robot, assembly)
        assert assembly.refinement == "newton"
        assert verdict.kind == "none", verdict.reason
        assert verdict.accuracy < 0.1 * verdict.sigma_ratio
        sigmas.append(verdict.sigma_ratio / offset)
    reference = kinematics.assemble(on_cylinder(1.0, 0.2, 1e-3))
    slope = evaluate(kinematics.robot, reference).sigma_ratio / 1e-3
    assert sigmas == pytest.approx([slope, slope], rel=2e-2)


def test_within_accuracy_the_verdict_says_so(kinematics: Kinematics) -> None:
    # 3e-8 off the set, double precision cannot resolve sigma against 1e-9.
    assembly = kinematics.assemble(on_cylinder(1.0, 0.2, 3e-8))
    verdict = evaluate(kinematics.robot, assembly)
    assert verdict.accuracy > verdict.tolerance
    if verdict.kind != "none":
        assert verdict.within_accuracy
        assert f"singular within accuracy {verdict.accuracy:.2g}" in verdict.reason
    else:
        assert verdict.sigma_ratio > verdict.accuracy


def test_the_issues_pair_gives_a_real_assembly() -> None:
    # The legs in the base plane (z = 0) are a singular root of the closure; continuing
    # from it used to land on a platform turned by 1.2e-3 rad, class general, det -1983.
    analyzer = Analyzer(load_undeclared(UPU))
    first, second = analyzer.along(
        [{"x": 0.02, "y": -0.01, "z": 0.0}, {"x": 0.3, "y": 0.0, "z": 0.35}]
    )
    assert first.kind == "constraint" and first.assembly is not None
    assert first.assembly.nullity >= 1
    assert second.assembly is not None
    assert np.max(np.abs(second.assembly.pose[3:])) < 1e-11
    assert second.kind == "constraint" and second.klass == "I"
    assert second.det is not None and abs(second.det) < 1e-10
    alone = analyzer.at_task({"x": 0.3, "y": 0.0, "z": 0.35})
    assert alone.assembly is not None
    assert np.allclose(alone.assembly.pose, second.assembly.pose, atol=1e-12)
    # Continued (in short steps, as one long step near the cylinder can jump to a turned
    # working mode) and from the reference, the assembly is the same: nothing to report.
    assert second.message == ""


def test_continuation_near_the_cylinder_keeps_the_translational_mode(
    kinematics: Kinematics,
) -> None:
    # One Newton run from a regular neighbour 0.01 off the cylinder used to end on a
    # platform turned by ~1e-3 rad (a turned working mode passing nearby).
    for before, after in [((-0.3, 0.02), (-0.3, 0.01)), ((0.3, 0.01), (0.3, 0.0))]:
        start = kinematics.assemble({"x": before[0], "y": before[1], "z": 0.35})
        assembly = kinematics.assemble({"x": after[0], "y": after[1], "z": 0.35}, start=start)
        assert assembly.ok
        assert np.max(np.abs(assembly.pose[3:])) < 1e-11, assembly.pose


def test_after_a_singular_pose_the_declared_working_mode_is_kept() -> None:
    # Through the base plane: continuation turns the legs below it, and a solve from the
    # reference reaches negative strokes (each leg through its base U), which is none of
    # a UPU leg's named working modes; either way the pose is solved in the declared
    # modes (docs/conventions.md, "Working modes of a numeric solve"): the same assembly
    # after the singular pose as alone, with no working-mode note.
    analyzer = Analyzer(load_undeclared(UPU))
    above, on, below = analyzer.along([{"x": 0.05, "y": 0.0, "z": z} for z in (0.05, 0.0, -0.05)])
    assert (above.kind, on.kind, below.kind) == ("none", "constraint", "none")
    declared = analyzer.modes_of()
    fresh = analyzer.at_task({"x": 0.05, "y": 0.0, "z": -0.05})
    assert below.modes == fresh.modes == declared and below.message == fresh.message == ""
    assert abs(fresh.det or 0.0) == pytest.approx(abs(below.det or 0.0), rel=1e-9)
    assert below.assembly is not None and fresh.assembly is not None
    joints = sorted(fresh.assembly.joint_values)
    wrapped = [
        (a - b + np.pi) % (2 * np.pi) - np.pi
        for name in joints
        for a, b in zip(
            below.assembly.joint_values[name], fresh.assembly.joint_values[name], strict=True
        )
    ]
    assert np.max(np.abs(wrapped)) <= 1e-9
    # ... and the reference solve's own answer (negative strokes) is named by no mode.
    kinematics = analyzer.kinematics
    reached = kinematics._assemble_from({"x": 0.05, "y": 0.0, "z": -0.05}, None, 1e-9)
    assert reached.ok and None in kinematics.modes_of(reached.pose, reached.q)


def test_both_conditions_at_z0_are_said(kinematics: Kinematics) -> None:
    result = Analyzer(kinematics.robot).at_task({"x": 0.07, "y": 0.03, "z": 0.0})
    assert result.kind == "constraint"
    conditions = result.conditions()
    assert abs(conditions["actuation"][1]) < 1e-10 and abs(conditions["constraint"][1]) < 1e-10
    assert "the actuation wrenches are dependent too" in result.reason
    assert "Fig. 1 (b)" in result.case and "Fig. 1 (e)" in result.case


def test_the_class_is_kept_from_the_structure() -> None:
    # A constraint couple tilted by rounding into a screw of tiny pitch is no couple to
    # the class test; the robot's structure (class I at a regular pose) reads it as one.
    import dataclasses

    from gcasing.classify import classify
    from gcasing.wrenches import governing_line

    analyzer = Analyzer(load_undeclared(UPU))
    assert analyzer.structure is not None and analyzer.structure.klass == "I"
    result = analyzer.at_task({"x": 0.02, "y": -0.01, "z": 0.3})
    verdict = result.verdict
    assert verdict is not None
    leg = verdict.legs[0]
    couple = leg.constraint[0]
    tilted = couple.screw + np.r_[1e-4 * couple.direction, np.zeros(3)]
    screw = governing_line(
        tilted, leg=leg.leg, role="constraint", origin=verdict.origin, length_scale=0.3
    )
    assert screw.type == "screw"
    legs = (dataclasses.replace(leg, constraint=(screw,)), *verdict.legs[1:])
    rows = (screw, *verdict.rows[1:])
    damaged = dataclasses.replace(verdict, legs=legs, rows=rows)
    assert classify(analyzer.robot, damaged).klass == "general"
    kept = analyzer.classify(damaged)
    assert kept.klass == "I"
    # Its conditions are those of the undamaged rows to the size of the tilt.
    for name, condition in result.classification.conditions().items():  # type: ignore[union-attr]
        assert kept.conditions()[name].unit == pytest.approx(condition.unit, abs=1e-3)

"""Files closed only to their printed precision (gcasing/model/precision.py, loops.mount).

The double parallelogram of tests/data/precision/ (generate.py) is written twice: in
full (it closes exactly) and to 6 significant digits, as exporters write it (no exact
closure: the oracle's least-squares residual is about 2e-7 m). The rounded file must
mount to the least-squares closure, say so, and have the design's mobility; a file 1 mm
open must still be refused. The reference values come from ``tests/precision_oracle.py``
(numpy forward kinematics of the URDF text, no Pinocchio, no gcasing).
"""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.io.loop_report import session_document, session_header
from gcasing.model.loop_actuation import sub_model
from gcasing.model.loop_files import read_loop_model
from gcasing.model.loops import CLOSURE_TOL
from gcasing.model.mounting import MountingError, mount
from gcasing.model.precision import (
    MIN_DIGITS,
    RANK_FACTOR,
    ClosureTolerance,
    closure_tolerance,
    file_precision,
    rank_tolerance,
)
from gcasing.verdict.loopsession import LoopSession
from gcasing.verdict.loopsing import generic_ranks
from tests.precision_oracle import Oracle

DATA = Path(__file__).resolve().parent / "data" / "precision"
SIDECAR = DATA / "robot.yaml"
runner = CliRunner()


def oracle(name: str) -> Oracle:
    return Oracle(DATA / f"{name}.urdf", SIDECAR)


def test_the_rounded_file_has_no_exact_closure_and_the_exact_one_has() -> None:
    q = np.zeros(4)
    _, exact = oracle("exact").least_squares(q)
    _, rounded = oracle("rounded").least_squares(q)
    assert exact < 1e-14
    assert 5e-8 < rounded < 1e-6  # the rounding's order: no closure to better than this
    assert oracle("exact").mobility(q) == 1  # the design: one degree of freedom


def _lengths(path: Path) -> list[float]:
    root = ET.parse(path).getroot()
    return [float(w) for o in root.iter("origin") for w in o.get("xyz", "").split()]


def test_file_precision_bounds_the_rounding_the_file_carries() -> None:
    """The rounding unit read from the digits bounds every length's actual rounding
    (the full numbers of exact.urdf against their 6-digit prints) and is not loose by
    more than the last digit's ten."""
    precision = file_precision(DATA / "rounded.urdf")
    assert precision is not None
    assert precision.digits == (6, 6)
    errors = np.abs(np.subtract(_lengths(DATA / "exact.urdf"), _lengths(DATA / "rounded.urdf")))
    assert float(np.max(errors)) <= precision.length_m
    assert float(np.max(errors)) > precision.length_m / 10
    full = file_precision(DATA / "exact.urdf")
    assert full is not None and full.length_m < 1e-15


def test_a_file_of_short_numbers_is_taken_as_exact_to_six_digits(tmp_path: Path) -> None:
    """Hand-written numbers ("0.25") are exact: the precision is at least MIN_DIGITS."""
    path = tmp_path / "hand.urdf"
    path.write_text(
        '<robot name="hand"><link name="a"/><link name="b"/>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        '<origin xyz="0.25 0 0.1" rpy="0 0.5 0"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>',
        encoding="utf-8",
    )
    precision = file_precision(path)
    assert precision is not None
    assert precision.digits == (MIN_DIGITS, MIN_DIGITS)
    assert precision.length_m == pytest.approx(0.5 * 10.0 ** (-1 - MIN_DIGITS + 1))


def test_the_rounded_file_mounts_to_its_least_squares_closure_with_the_design_mobility() -> None:
    lm = read_loop_model(DATA / "rounded.urdf")
    session = LoopSession.open(lm)
    start = session.start
    _, least = oracle("rounded").least_squares(np.zeros(4))
    assert start.tolerance_source == "file precision"
    assert least <= start.residual[0] <= 1.2 * least  # the least-squares point, to 20%
    assert start.residual[0] < start.tolerance[0]
    pose = session.at({})
    assert pose.verdict is not None
    design = LoopSession.open(read_loop_model(DATA / "exact.urdf"))
    assert design.start.residual[0] < 1e-14 and design.start.tolerance_source == "file precision"
    assert (
        pose.verdict.mobility == design.generic.mobility == oracle("exact").mobility(np.zeros(4))
    )
    assert session.generic.mobility == 1 and pose.verdict.actuation == "full"
    # The rank tolerance follows the residual; at --tolerance alone the redundant
    # closure would read rigidifying (mobility 0): the rule is what makes it 1.
    assert session.tol == pytest.approx(RANK_FACTOR * start.relative_residual)
    assert generic_ranks(lm, start.q, 1e-9, closure=session.closure).mobility == 0
    # Closed to its precision already: mounting does not wander along the closure.
    assert start.distance < 1e-4
    # Continuation mounts each step to the same precision (the crank turned 0.3 rad).
    turned = session.at({"j_a": 0.3})
    assert turned.status == "closed" and turned.verdict is not None
    assert turned.mounting.residual[0] < turned.mounting.tolerance[0]
    assert turned.verdict.mobility == 1 and not turned.verdict.singular


def test_the_outputs_state_the_residual_and_the_tolerance() -> None:
    session = LoopSession.open(read_loop_model(DATA / "rounded.urdf"))
    header = "\n".join(session_header(session))
    start = session.start
    assert f"residual {start.residual[0]:.2g} m" in header
    assert (
        f"(tolerance {start.tolerance[0]:.2g} m, {start.tolerance[1]:.2g} rad (file precision"
        in header
    )
    assert f"tolerance {session.tol:g} ({RANK_FACTOR:g} x the relative closure residual" in header
    mounting = json.loads(json.dumps(session_document(session, [])))["mounting"]
    assert mounting["tolerance_source"] == "file precision"
    assert mounting["tolerance"]["position_m"] == start.tolerance[0]
    assert mounting["residual"]["position_m"] == start.residual[0]


@pytest.mark.parametrize("gap", [1e-6, 1e-3])
def test_a_file_open_by_a_distance_is_mounted_to_it_or_refused(gap: float) -> None:
    """cut_b_1z moved out of the plane by ``gap``: no joint takes it back, so the
    least-squares residual is ``gap`` to the rounding's order (the oracle's too); 1e-6 m
    is within the file's precision, 1e-3 m is not."""
    name = f"gap-{gap:g}"
    _, least = oracle(name).least_squares(np.zeros(4))
    assert abs(least - gap) < 3e-7
    lm = read_loop_model(DATA / f"{name}.urdf", SIDECAR)
    if gap < 1e-4:
        start = LoopSession.open(lm).start
        assert abs(start.residual[0] - least) < 2e-7
        return
    with pytest.raises(MountingError, match=r"residual 0\.001 m, 0 rad .*\(tolerance [0-9.e-]+ m"):
        LoopSession.open(lm)
    result = runner.invoke(app, ["check", str(DATA / f"{name}.urdf")])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "(file precision: 6 and 6 significant digits)" in lines[0]


def test_closure_tolerance_overrides_the_file_precision() -> None:
    rounded = str(DATA / "rounded.urdf")
    result = runner.invoke(app, ["check", rounded, "--closure-tolerance", "1e-8"])
    assert result.exit_code == 2
    assert re.search(
        r"residual 1\.\d+e-07 m, 0 rad .*\(tolerance 1e-08 m, 1e-08 rad \(--closure-tolerance\)\)",
        result.output,
    )
    for command in (["scan", rounded, "--range", "j_a=0:0.2:3"], ["explain", rounded]):
        result = runner.invoke(app, [*command, "--closure-tolerance", "1e-8"])
        assert result.exit_code == 2 and "(--closure-tolerance))" in result.output, command
    lm = read_loop_model(DATA / "gap-0.001.urdf", SIDECAR)
    session = LoopSession.open(lm, closure=closure_tolerance(lm, 0.01))
    assert session.start.tolerance == (0.01, 0.01)
    assert session.start.tolerance_source == "--closure-tolerance"
    assert abs(session.start.residual[0] - 1e-3) < 3e-7


def test_closure_tolerance_is_for_closed_loop_files() -> None:
    result = runner.invoke(
        app,
        [
            "check",
            str(Path(__file__).resolve().parent.parent / "robots" / "3-upu.yaml"),
            "--closure-tolerance",
            "1e-6",
        ],
    )
    assert result.exit_code == 2
    assert "--closure-tolerance is for closed-loop files" in result.output


def test_the_default_is_the_exact_closure() -> None:
    lm = read_loop_model(DATA / "rounded.urdf")
    default = ClosureTolerance()
    assert default.limits(lm, lm.neutral()) == (CLOSURE_TOL * lm.length_scale, CLOSURE_TOL)
    with pytest.raises(MountingError, match=r"tolerance [0-9.e-]+ m, 1e-10 rad \(default\)"):
        mount(lm, lm.neutral())
    assert rank_tolerance(1e-9, 1e-14) == 1e-9
    assert file_precision(DATA / "no-such.urdf") is None
    assert file_precision(SIDECAR) is None  # not XML


def test_toddlerbot_neck_is_a_parallelogram_to_its_printed_precision() -> None:
    """ToddlerBot 2XC's neck (an onshape-to-robot export, tests/data/menagerie/
    toddlerbot_2xc: its two rods' cut revolutes as ``connect`` pairs, 8 decimals): the
    design is a parallelogram with one motor, neck_pitch_act, so mobility 1, fully
    actuated; read to 1e-9 its redundant closure would make it rigid."""
    lm = read_loop_model(DATA.parent / "menagerie" / "toddlerbot_2xc" / "toddlerbot_2xc.xml")
    whole = LoopSession.open(lm)
    assert whole.start.tolerance_source == "file precision"
    assert 1e-9 < whole.start.residual[0] < whole.start.tolerance[0] < 1e-6
    neck = ["neck_pitch", "neck_pitch_act", "neck_pitch_front", "neck_pitch_back"]
    session = LoopSession.open(sub_model(lm, neck, lm.loops, ["neck_pitch_act"]))
    pose = session.at({})
    assert pose.verdict is not None
    assert (pose.verdict.mobility, pose.verdict.actuation) == (1, "full")
    assert (
        generic_ranks(session.model, session.start.q, 1e-9, closure=session.closure).mobility == 0
    )
    # With the neck's yaw free too: it turns the whole loop, both ends alike (its column
    # of K is of the residual's order only), so one more motion, not one more constraint.
    # The file couples neck_yaw_driven to neck_yaw_drive (a <joint> equality): held, the
    # drive locks it; free, the coupled pair is that one more motion.
    yaw = ["neck_yaw_driven", "neck_yaw_drive"]
    locked = sub_model(lm, [*neck, yaw[0]], lm.loops, ["neck_pitch_act"])
    assert LoopSession.open(locked).generic.mobility == 1
    yawing = sub_model(lm, [*neck, *yaw], lm.loops, ["neck_pitch_act"])
    assert LoopSession.open(yawing).generic.mobility == 2


def _generator() -> ModuleType:
    """tests/data/precision/generate.py, the files' writer."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("precision_generate", DATA / "generate.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("fraction", [0.5, 2.0])
def test_the_decision_is_the_tolerance_itself(tmp_path: Path, fraction: float) -> None:
    """A 6-digit file open by half its own tolerance mounts, by twice it is refused."""
    tolerance = LoopSession.open(read_loop_model(DATA / "rounded.urdf")).start.tolerance[0]
    path = tmp_path / "open.urdf"
    path.write_text(_generator().urdf("%.6g", fraction * tolerance), encoding="utf-8")
    lm = read_loop_model(path, SIDECAR)
    if fraction < 1:
        start = LoopSession.open(lm).start
        assert abs(start.residual[0] - fraction * tolerance) < 1e-6
        assert start.residual[0] <= start.tolerance[0]
        return
    with pytest.raises(MountingError, match="no closed configuration found"):
        LoopSession.open(lm)


def test_a_spherical_four_bar_rounded_to_six_digits_keeps_its_one_motion() -> None:
    """tests/data/precision/spherical (generate.py): rounded, the four axes no longer
    meet in one point and a spatial 4R loop is rigid, so the file has no exact closure
    (the oracle's least-squares residual, about 1e-7 m); it mounts to that residual with
    the spherical design's mobility 1 (the oracle's of the full file; 0 at 1e-9)."""
    folder = DATA / "spherical"
    exact = Oracle(folder / "exact.urdf", folder / "robot.yaml")
    rounded = Oracle(folder / "rounded.urdf", folder / "robot.yaml")
    q = np.zeros(3)
    assert exact.least_squares(q)[1] < 1e-14
    _, least = rounded.least_squares(q)
    assert 1e-8 < least < 1e-6
    lm = read_loop_model(folder / "rounded.urdf")
    session = LoopSession.open(lm)
    assert least <= session.start.residual[0] <= 1.2 * least
    pose = session.at({})
    assert pose.verdict is not None
    assert pose.verdict.mobility == exact.mobility(q) == 1
    assert generic_ranks(lm, session.start.q, 1e-9, closure=session.closure).mobility == 0


def test_a_spherical_parallel_manipulator_rounded_keeps_its_three_rotations() -> None:
    """tests/data/precision/spm (generate.py): a 3-RRR spherical parallel manipulator
    whose legs 2 and 3 end on a ball, as onshape-to-robot writes the Orbita. Rounded to
    6 digits its axes miss the centre by ~1e-7 m: the closure verdict (mobility 3, the
    oracle's of the exact file) and the derived robot both take the rank tolerance the
    file's precision sets, so the platform keeps its three rotations (task rx, ry, rz)
    and the Grassmann-Cayley determinant is the exact file's to the file's precision.
    With the derived robot's rank tolerance left at 1e-9, the rounded file's platform
    had one rotation, and no determinant."""
    folder = DATA / "spm"
    exact = Oracle(folder / "exact.urdf", folder / "robot.yaml")
    documents = {}
    for name in ("exact", "rounded"):
        result = CliRunner().invoke(
            app, ["check", str(folder / f"{name}.urdf"), "--format", "json"]
        )
        assert result.exit_code == 0, result.output
        documents[name] = json.loads(result.output)
    rounded = documents["rounded"]
    assert rounded["tolerance"] > 1e3 * rounded["requested_tolerance"]  # raised by precision
    for document in documents.values():
        pose = document["poses"][0]
        assert (pose["mobility"], pose["verdict"]) == (exact.mobility(np.zeros(7)), "regular")
        assert document["topology"]["task"] == ["rx", "ry", "rz"]
        assert pose["gca"]["kind"] == "none"
    det = [documents[name]["poses"][0]["gca"]["det"] for name in ("exact", "rounded")]
    assert abs(det[0]) > 0.1 and abs(det[1] - det[0]) < 1e-4 * abs(det[0])

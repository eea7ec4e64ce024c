"""Working and assembly modes: named, asked for, kept by check and scan alike.

The assembly mode's sign (gcasing.analysis.aspect_sign, from the actuation wrenches
and the actuated joint screws) is checked against finite differences of the actuated
joint values that the closed forms give at neighbouring task poses in the same
working modes: an independent computation of det(∂q_a/∂task).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcasing.analysis import Analyzer, aspect_sign
from gcasing.loader import load
from gcasing.modes import every_mode, with_modes
from gcasing.model import POSE_COORDINATES

ROBOTS = Path(__file__).resolve().parent.parent / "robots"


def _actuated(analyzer: Analyzer, task: dict[str, float]) -> np.ndarray:
    assembly = analyzer.kinematics.assemble(task)
    assert assembly.ok, assembly.message
    values = assembly.joint_values
    return np.array([values[j.name][0] for j in analyzer.robot.actuated_joints()])


def _fd_sign(analyzer: Analyzer, task: dict[str, float], h: float = 1e-6) -> float:
    """sign det(∂q_a/∂task) by central differences of the closed forms' joint values."""
    columns = []
    for name in analyzer.robot.task:
        step = h * (analyzer.robot.length_scale if name in ("x", "y", "z") else 1.0)
        up = _actuated(analyzer, {**task, name: task[name] + step})
        down = _actuated(analyzer, {**task, name: task[name] - step})
        columns.append((up - down) / (2 * step))
    return float(np.sign(np.linalg.det(np.array(columns).T)))


@pytest.mark.parametrize("name", ["3-rps", "3-prs", "3-upu", "delta-linear", "gough-stewart"])
def test_assembly_sign_is_the_sign_of_the_actuated_joints_jacobian(name: str) -> None:
    robot = load(ROBOTS / f"{name}.yaml")
    rng = np.random.default_rng(11)
    combos = every_mode(robot)
    picked = [
        combos[int(k)] for k in rng.choice(len(combos), size=min(4, len(combos)), replace=False)
    ]
    checked = 0
    for modes in picked:
        analyzer = Analyzer(with_modes(robot, modes))
        for _ in range(3):
            task = {
                n: float(robot.home[POSE_COORDINATES.index(n)])
                + rng.uniform(-0.04, 0.04) * (robot.length_scale if n in ("x", "y", "z") else 1.0)
                for n in robot.task
            }
            result = analyzer.at_task(task)
            if result.status != "assembled" or result.kind != "none":
                continue
            assert result.assembly is not None and result.verdict is not None
            sign = aspect_sign(robot, result.assembly, result.verdict)
            assert sign == _fd_sign(analyzer, task), (modes, task)
            checked += 1
    assert checked >= 4


def test_every_working_mode_of_a_pose_is_named_and_solved_in_it() -> None:
    """--all-modes: the 3-RPS's 8 working modes at a random pose, each result in the mode
    it names; its actuated joint values are that mode's closed-form solution (the
    slider's two roots: |leg| the same, the sign of the length the mode's)."""
    robot = load(ROBOTS / "3-rps.yaml")
    combos = every_mode(robot)
    assert len(combos) == 8 and len({tuple(c.values()) for c in combos}) == 8
    task = {"z": 0.37, "rx": 0.07, "ry": -0.05}
    lengths = []
    for modes in combos:
        result = Analyzer(with_modes(robot, modes)).at_task(task)
        assert result.status == "assembled"
        assert result.modes == modes
        lengths.append(_actuated(Analyzer(with_modes(robot, modes)), task))
    lengths_arr = np.array(lengths)
    # Each leg takes exactly two values across the modes, one per mode of that leg.
    for leg in range(3):
        by_mode = {c[f"leg{leg + 1}"]: set() for c in combos}
        for c, value in zip(combos, lengths_arr[:, leg], strict=True):
            by_mode[c[f"leg{leg + 1}"]].add(round(float(value), 9))
        assert all(len(v) == 1 for v in by_mode.values()) and len(by_mode) == 2


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", "from gcasing.cli import app; app()", *args],
        capture_output=True,
        text=True,
        check=False,
    )


def test_check_and_scan_agree_in_a_declared_mode() -> None:
    """The same pose from check and from a scan, with a leg in its other mode: the same
    modes, det and σ to 1e-9; the scan's summary counts no mode change."""
    pose = "z=0.35,rx=0.05,ry=-0.02"
    checked = _cli(
        "check",
        str(ROBOTS / "3-rps.yaml"),
        "--pose",
        pose,
        "--mode",
        "leg2=slider-",
        "--format",
        "json",
    )
    assert checked.returncode == 0, checked.stderr
    one = json.loads(checked.stdout)["results"][0]
    scanned = _cli(
        "scan",
        str(ROBOTS / "3-rps.yaml"),
        "--range",
        "z=0.3:0.35:6",
        "--range",
        "rx=0.05:0.05:1",
        "--range",
        "ry=-0.02:-0.02:1",
        "--mode",
        "leg2=slider-",
        "--format",
        "json",
    )
    assert scanned.returncode == 0, scanned.stderr
    document = json.loads(scanned.stdout)
    last = document["results"][-1]
    assert (
        one["modes"] == last["modes"] == {"leg1": "slider+", "leg2": "slider-", "leg3": "slider+"}
    )
    assert (
        abs(one["det"] - last["det"]) <= 1e-9
        and abs(one["sigma_ratio"] - last["sigma_ratio"]) <= 1e-9
    )
    assert document["summary"]["mode_changes"] == 0


def test_a_mode_the_leg_does_not_have_is_one_line_exit_2() -> None:
    bad = _cli("check", str(ROBOTS / "3-rps.yaml"), "--mode", "leg1=elbow+")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1
    assert "slider+, slider-" in bad.stderr
    unknown = _cli("check", str(ROBOTS / "3-rps.yaml"), "--mode", "leg9=slider+")
    assert unknown.returncode == 2 and "no leg 'leg9'" in unknown.stderr
    none = _cli("check", str(ROBOTS / "mcgill-smg.yaml"), "--all-modes")
    assert none.returncode == 2 and "closed-form" in none.stderr

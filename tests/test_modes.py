"""Working and assembly modes: named, asked for, kept by check and scan alike.

The assembly mode's sign (gcasing.verdict.analysis.aspect_sign, from the actuation wrenches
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

from gcasing.kinematics.modes import every_mode, with_modes
from gcasing.model.loader import load
from gcasing.model.robot import POSE_COORDINATES
from gcasing.verdict.analysis import Analyzer, aspect_sign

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


def test_a_mode_the_leg_does_not_have_is_one_line_exit_2(tmp_path: Path) -> None:
    bad = _cli("check", str(ROBOTS / "3-rps.yaml"), "--mode", "leg1=elbow+")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1
    assert "slider+, slider-" in bad.stderr
    unknown = _cli("check", str(ROBOTS / "3-rps.yaml"), "--mode", "leg9=slider+")
    assert unknown.returncode == 2 and "no leg 'leg9'" in unknown.stderr
    # The SMG without its declared Schönflies motion: its R Pa Pa R legs have no closed
    # form then (gcasing.kinematics.legs_planar covers them only where rx and ry are kept).
    text = (ROBOTS / "mcgill-smg.yaml").read_text(encoding="utf-8")
    undeclared = tmp_path / "smg-undeclared.yaml"
    undeclared.write_text(
        "\n".join(x for x in text.splitlines() if not x.startswith("motion:")) + "\n",
        encoding="utf-8",
    )
    none = _cli("check", str(undeclared), "--all-modes")
    assert none.returncode == 2 and "closed-form" in none.stderr


def _scan_3upu(*ranges: str) -> subprocess.CompletedProcess[str]:
    """``gcasing scan robots/3-upu.yaml --range ... --format json``."""
    grid = [part for r in ranges for part in ("--range", r)]
    return _cli("scan", str(ROBOTS / "3-upu.yaml"), *grid, "--format", "json")


def test_the_mirrored_3upu_is_the_other_assembly_mode_in_check_and_scan() -> None:
    """Tsai's 3-UPU has its base and platform joints in the planes z = 0 of their frames,
    so the translated platform at (x, y, z) and at (x, y, −z) has the same leg lengths:
    two solutions of the forward problem, separated by the actuation singularity z = 0.
    At random (x, y, |z|), check says `reference` above and `other` below, the actuated
    joint values are equal, and a scan along z gives the same labels row by row."""
    robot = load(ROBOTS / "3-upu.yaml")
    analyzer = Analyzer(robot)
    rng = np.random.default_rng(5)
    for _ in range(4):
        x, y = rng.uniform(-0.05, 0.05, 2)
        z = float(rng.uniform(0.15, 0.4))
        up = analyzer.at_task({"x": x, "y": y, "z": z})
        down = analyzer.at_task({"x": x, "y": y, "z": -z})
        assert (up.assembly_mode, down.assembly_mode) == ("reference", "other")
        np.testing.assert_allclose(
            _actuated(analyzer, {"x": x, "y": y, "z": z}),
            _actuated(analyzer, {"x": x, "y": y, "z": -z}),
            atol=1e-12,
        )
    scanned = _scan_3upu("x=0.013:0.013:1", "y=-0.021:-0.021:1", "z=-0.35:0.35:8")
    assert scanned.returncode == 0, scanned.stderr
    rows = json.loads(scanned.stdout)["results"]
    for row in rows:
        alone = analyzer.at_task(row["task"])
        assert (
            row["assembly"]
            == alone.assembly_mode
            == ("reference" if row["task"]["z"] > 0 else "other")
        )
        # A scan orients its rows to follow the walk (docs/conventions.md, "Fast scans"):
        # the det's sign may differ from a lone pose's canonical one, never its size.
        assert abs(abs(row["det"]) - abs(alone.det)) <= 1e-9


def test_a_scan_reports_each_crossing_of_the_3upu_constraint_cylinder() -> None:
    """Tsai's 3-UPU (the bundled dimensions) is constraint-singular on the cylinder
    x² + y² = 0.3² (the README; Kanaan et al., Fig. 1 (e)), where det has a simple zero
    across which it changes sign along a walk. A grid of lines along y at several x
    crosses it twice on every line with |x| < 0.3 and never on the others: the summary
    counts exactly those crossings, each pair of poses reported brackets the circle, and
    the working modes stay the declared ones."""
    xs = np.linspace(-0.37, 0.37, 7)
    scanned = _scan_3upu("x=-0.37:0.37:7", "y=-0.41:0.43:29", "z=0.3:0.3:1")
    assert scanned.returncode == 0, scanned.stderr
    summary = json.loads(scanned.stdout)["summary"]
    assert summary["crossings"] == 2 * int(np.sum(np.abs(xs) < 0.3))
    assert summary["mode_changes"] == 0
    for pair in summary["crossed"]:
        radii = [np.hypot(pair[k]["x"], pair[k]["y"]) for k in ("from", "to")]
        assert min(radii) < 0.3 < max(radii)
    modes = {r["modes"]["leg1"] for r in json.loads(scanned.stdout)["results"]}
    assert modes == {"U-"}
    # A line along the first axis, whose neighbours sit in different slabs (blocks).
    along = _scan_3upu("x=-0.41:0.39:9", "y=0.013:0.013:1", "z=0.3:0.3:1")
    summary = json.loads(along.stdout)["summary"]
    assert summary["crossings"] == 2
    for pair in summary["crossed"]:
        radii = [np.hypot(pair[k]["x"], pair[k]["y"]) for k in ("from", "to")]
        assert min(radii) < 0.3 < max(radii)


@pytest.mark.parametrize(
    ("name", "ranges"),
    [
        ("planar-3rpr", ["x=0.12:0.32:7", "y=0.1:0.3:7", "rz=0.1:0.1:1"]),
        ("spherical-3rrr", ["rx=-0.6:0.6:7", "ry=-0.6:0.6:7", "rz=0.3:0.3:1"]),
        ("five-bar", ["x=0.0:0.2:7", "y=0.25:0.4:7"]),
    ],
)
def test_the_batch_of_a_planar_or_spherical_robot_is_the_per_pose_path(
    name: str, ranges: list[str]
) -> None:
    """Their constraint spans hold forces (a planar platform's Fz, a spherical one's
    three forces through the centre), repeated by every leg: the batch takes the same
    principal basis as the per-pose path, and gives its |det|, σ, kind and assembly
    mode at every pose of a grid."""
    from gcasing.engine.scan import BatchEvaluator
    from gcasing.io.poses import grid_from_ranges

    robot = load(Path(__file__).resolve().parent / "data" / "modes" / f"{name}.yaml")
    evaluator = BatchEvaluator(robot)
    assert evaluator.supported
    grid = grid_from_ranges(ranges, robot)
    blocks = list(evaluator.workspace_blocks(grid, workers=1))
    assert sum(int(b.regular.sum()) for b in blocks) > 0  # the batch did the work
    for row in (r for b in blocks for r in b.rows()):
        alone = evaluator.analyzer.at_task(row.task)
        assert (row.status, row.kind, row.assembly_mode, row.modes) == (
            alone.status,
            alone.kind,
            alone.assembly_mode,
            alone.modes,
        )
        if alone.det is not None and row.det is not None:
            assert abs(abs(row.det) - abs(alone.det)) <= 1e-12
            assert row.sigma_ratio is not None and alone.sigma_ratio is not None
            assert abs(row.sigma_ratio - alone.sigma_ratio) <= 1e-12


def test_scan_all_modes_scans_every_combination_as_check_all_modes_sees_each_pose() -> None:
    """scan --all-modes: one document per combination of the 3-RPS's working modes, each
    row in its document's modes (no mode change), its |det| and σ those check
    --all-modes gives at the same pose in the same modes; --plot is refused (one map
    per run)."""
    ranges = [
        "--range",
        "z=0.33:0.39:3",
        "--range",
        "rx=0.04:0.04:1",
        "--range",
        "ry=-0.02:-0.02:1",
    ]
    scanned = _cli("scan", str(ROBOTS / "3-rps.yaml"), *ranges, "--all-modes", "--format", "json")
    assert scanned.returncode == 0, scanned.stderr
    documents = json.loads(scanned.stdout)
    assert len(documents) == 8
    checked = json.loads(
        _cli(
            "check",
            str(ROBOTS / "3-rps.yaml"),
            "--pose",
            "0.39,0.04,-0.02",
            "--all-modes",
            "--format",
            "json",
        ).stdout
    )["results"]
    seen = set()
    for document in documents:
        modes = {
            r["modes"]["leg1"] + r["modes"]["leg2"] + r["modes"]["leg3"]
            for r in document["results"]
        }
        assert len(modes) == 1 and document["summary"]["mode_changes"] == 0
        seen |= modes
        last = document["results"][-1]
        alone = next(r for r in checked if r["modes"] == last["modes"])
        assert abs(abs(alone["det"]) - abs(last["det"])) <= 1e-9
        assert abs(alone["sigma_ratio"] - last["sigma_ratio"]) <= 1e-9
    assert len(seen) == 8
    refused = _cli("scan", str(ROBOTS / "3-rps.yaml"), *ranges, "--all-modes", "--plot", "m.png")
    assert refused.returncode == 2 and "--all-modes" in refused.stderr


def test_a_mode_the_file_gives_badly_is_one_line_at_its_line(tmp_path: Path) -> None:
    """A `mode:` the leg does not have, or on a leg without a closed form, is one line
    naming the file, the line and the leg (docs/robot-format.md's form), exit 2."""
    rps = (ROBOTS / "3-rps.yaml").read_text(encoding="utf-8")
    bad = tmp_path / "rps.yaml"
    bad.write_text(
        rps.replace("        end: spherical\n", "        end: spherical\n        mode: elbow+\n")
    )
    line = 1 + rps.splitlines().index('      - name: "leg{i}"')  # the pattern's leg
    done = _cli("check", str(bad))
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert done.stderr == (
        f"gcasing: {bad}:{line}: leg 'leg1', mode: unknown working mode 'elbow+' "
        "(this leg's working modes: slider+, slider-)\n"
    )
    smg = (ROBOTS / "mcgill-smg.yaml").read_text(encoding="utf-8")
    plain = tmp_path / "smg.yaml"
    plain.write_text(
        "\n".join(x for x in smg.splitlines() if not x.startswith("motion:")).replace(
            "  - name: leg1\n", "  - name: leg1\n    mode: elbow+\n"
        )
    )
    done = _cli("check", str(plain))
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert (
        done.stderr.startswith(f"gcasing: {plain}:")
        and "leg 'leg1', mode: 'elbow+'" in done.stderr
    )
    assert "no closed-form inverse kinematics" in done.stderr

"""``check`` and ``scan`` give the same rows at the same poses, for every bundled robot
and every closed-loop test file (issue #25): status, kind, class, |det|, σ-ratio and the
conditions' magnitudes (robot files); status, verdict, kind, ranks, the relative
singular values and the Grassmann–Cayley row (closed-loop files).

Both run through the command line (JSON output, in process). ``scan`` takes a grid
(batched, with the per-pose path for delicate poses); ``check`` takes the grid's poses
from a CSV file, each assembled from the reference configuration on its own. The sign
of det and of the signed conditions follows the scan's walk and is the check's
canonical one (docs/conventions.md), so magnitudes are compared; the assembly mode
(the sign of det dq_a/dtask) is compared as it is. The grids cross each robot's
workspace edge or a singularity where one is near home, so that more than one kind
of row is compared for most robots.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from gcasing.cli import app

ROOT = Path(__file__).resolve().parent.parent

# Robot file → ranges of its scan (start:stop:count): a few poses around home.
GRIDS: dict[str, list[str]] = {
    "robots/3-upu.yaml": ["x=0.0:0.35:8", "y=-0.05:0.05:2", "z=0.3:0.4:2"],
    "robots/3-rps.yaml": ["z=0.35:0.45:3", "rx=-0.2:0.2:3", "ry=-0.2:0.2:3"],
    "robots/3-prs.yaml": ["z=0.25:0.35:3", "rx=-0.2:0.2:3", "ry=-0.2:0.2:3"],
    "robots/delta-linear.yaml": ["x=-0.6:0.6:7", "y=-0.04:0.04:2", "z=-0.05:0.05:2"],
    "robots/orthoglide.yaml": ["x=-0.3:0.3:5", "y=-0.3:0.3:3", "z=-0.05:0.05:2"],
    "robots/gough-stewart.yaml": ["x=-0.05:0.05:3", "rx=-0.3:0.3:3", "z=0.45:0.55:2"],
    "robots/verne.yaml": ["y=-0.05:0.3:8", "x=-0.02:0.02:2"],
    "robots/mcgill-smg.yaml": ["x=-0.1:0.35:5", "y=0.2:0.4:3"],
    "robots/solo12-stance.yaml": ["z=0.18:0.24:3", "x=-0.02:0.02:2"],
    "tests/data/mcgill-smg-parametric.yaml": ["x=-0.1:0.35:5", "y=0.2:0.4:3"],
}


def _run(args: list[str]) -> dict[str, Any]:
    result = CliRunner().invoke(app, args)
    assert result.exit_code in (0, 1), result.output
    document: dict[str, Any] = json.loads(result.stdout)
    return document


def _same(a: float | None, b: float | None, rel: float = 1e-9) -> bool:
    if a is None or b is None:
        return a is b
    return math.isclose(abs(a), abs(b), rel_tol=rel, abs_tol=1e-14)


def test_every_bundled_robot_has_a_grid() -> None:
    bundled = {f"robots/{p.name}" for p in (ROOT / "robots").glob("*.yaml")}
    assert bundled <= set(GRIDS)


@pytest.mark.parametrize("robot", sorted(GRIDS))
def test_check_and_scan_give_the_same_rows(robot: str, tmp_path: Path) -> None:
    path = str(ROOT / robot)
    args = ["scan", path, "--format", "json", "--no-progress"]
    for r in GRIDS[robot]:
        args += ["--range", r]
    scanned = _run(args)["results"]
    task = list(scanned[0]["task"])
    poses = tmp_path / "poses.csv"
    with poses.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(task)
        for row in scanned:
            writer.writerow([repr(row["task"][c]) for c in task])
    checked = _run(["check", path, "--poses", str(poses), "--format", "json"])["results"]
    assert len(checked) == len(scanned) > 1
    kinds = set()
    for s, c in zip(scanned, checked, strict=True):
        where = (robot, s["task"])
        assert c["task"] == s["task"], where
        assert (c["status"], c["kind"], c["class"]) == (s["status"], s["kind"], s["class"]), where
        kinds.add((s["status"], s["kind"]))
        assert _same(c["det"], s["det"]), (where, c["det"], s["det"])
        if s["sigma_ratio"] is not None and c["sigma_ratio"] is not None:
            assert _same(c["sigma_ratio"], s["sigma_ratio"]), where
        if s["status"] == "assembled" and s["kind"] == "none":
            assert c["assembly"] == s["assembly"] and c["modes"] == s["modes"], where
            for part in ("conditions", "conditions_unit"):
                assert set(c[part]) == set(s[part]), where
                for name, value in s[part].items():
                    assert _same(c[part][name], value), (where, part, name)
    assert ("assembled", "none") in kinds, robot


# Closed-loop files → the actuators a 3 × 3 (or 3) grid spans, ±0.1 rad about their
# mounted values: away from the singularities the files' homes are near (robot_delta's
# home has σ_parallel 5e-4, where a neighbour's path may change assembly mode).
LOOP_FILES: dict[str, list[str]] = {
    "docs/examples/5bar_linkage/robot.urdf": ["mot1", "mot2"],
    "docs/examples/5bar_linkage/5bar.yaml": ["mot1", "mot2"],
    "mjcf 5-bar": ["mot1", "mot2"],
    "tests/data/synthetic-loops/actuated_hip.urdf": ["mot_z", "mot_x"],
    "tests/data/synthetic-loops/branched_knee.urdf": ["mot_hip", "mot_knee"],
    "tests/data/synthetic-loops/crank_5bar.urdf": ["mot1", "mot2"],
    "tests/data/synthetic-loops/cross_4bar_offset.urdf": ["mot"],
    "tests/data/synthetic-loops/leaf_5bar.urdf": ["mot1", "mot2"],
    "tests/data/synthetic-loops/pendulum_5bar.urdf": ["mot1", "mot2"],
    "tests/data/cassie-mjcf-knee/knee.urdf": ["left-knee"],
    "tests/data/example-parallel-robots/cassie_like/robot.urdf": ["motor_knee", "motor_ankle"],
}
# Both mount each pose to the closure tolerance (1e-10 of the length scale) with the
# free motions at a stationary distance from the file's configuration: the measures
# agree to 5e-10 relative (the 5-bars, the hip); 1e-8 leaves a margin. The scan used to
# leave an idle spin where its neighbour's path put it: 5e-5 apart on the hip.
_LOOP_REL = 1e-8


def _loop_file(name: str, tmp_path: Path) -> str:
    if name != "mjcf 5-bar":
        return str(ROOT / name)
    from tests.test_loop_kinds import FIVEBAR_MJCF

    path = tmp_path / "5bar.xml"
    path.write_text(FIVEBAR_MJCF, encoding="utf-8")
    return str(path)


@pytest.mark.parametrize("name", sorted(LOOP_FILES))
def test_check_and_scan_give_the_same_rows_on_closed_loop_files(name: str, tmp_path: Path) -> None:
    """Each pose of a closed-loop scan, checked alone from the file's configuration
    (``check --actuators``), gives the scan's row: status, verdict, kind, ranks, the
    relative singular values, and where a platform is found the Grassmann–Cayley row."""
    path = _loop_file(name, tmp_path)
    home = _run(["check", path, "--format", "json"])["poses"][0]["actuators"]
    args = ["scan", path, "--format", "json", "--no-progress"]
    for actuator in LOOP_FILES[name]:
        value = home[actuator]
        args += ["--range", f"{actuator}={value - 0.1!r}:{value + 0.1!r}:3"]
    scanned = _run(args)["poses"]
    assert len(scanned) == 3 ** len(LOOP_FILES[name])
    for s in scanned:
        values = ",".join(f"{k}={v!r}" for k, v in s["actuators"].items())
        c = _run(["check", path, "--actuators", values, "--format", "json"])["poses"][0]
        where = (name, s["actuators"])
        for key in ("status", "verdict", "kind", "actuation", "mobility", "actuated_rank", "idle"):
            assert c[key] == s[key], (where, key)
        for key in ("sigma_parallel", "sigma_serial", "measure"):
            assert _same(c[key], s[key], _LOOP_REL), (where, key, c[key], s[key])
        assert (c.get("gca") is None) == (s.get("gca") is None), where
        if s.get("gca"):
            g, h = c["gca"], s["gca"]
            for key in ("status", "kind", "class", "assembly", "modes"):
                assert g[key] == h[key], (where, key)
            for key in ("det", "sigma_ratio"):
                assert _same(g[key], h[key], _LOOP_REL), (where, key, g[key], h[key])

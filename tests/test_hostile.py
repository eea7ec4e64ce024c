"""A corpus of hostile and malformed inputs (issue #11), generated here, not stored.

Every case is a command line a user or an attacker might type, with the files it
needs written into a temporary folder. All cases run in one subprocess (one import of
numpy and Pinocchio) under a 3 GB address-space limit, through the installed
``gcasing`` entry point, each with its own captured stdout and stderr and its wall
time. Each must exit 2 with exactly one line on stderr, ``gcasing: ...``, naming the
file, the element and the value (the case's ``says`` fragments, case-insensitive),
with no traceback, within ``SECONDS`` and without exhausting memory.
"""

from __future__ import annotations

import json
import re
import resource
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from tests.robotfiles import ROBOTS_DIR

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"
UPU = ROBOTS_DIR / "3-upu.yaml"  # parametric (docs/parameters.md)
EXPLICIT = DATA / "explicit"  # the explicit forms of the parametric robots
SECONDS = 20.0  # per case; the slowest legitimate refusal (an 8 MiB file) takes ~2 s
ADDRESS_SPACE = 3 * 1024**3


def billion_laughs(levels: int = 9) -> str:
    """478 bytes that expand to 10^9 strings (nine levels of ten aliases)."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, levels + 1):
        lines.append(f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 10)}]")
    return "\n".join(lines) + "\n"


def upu(old: str, new: str, count: int = 1) -> str:
    """The 3-UPU's explicit robot file with ``old`` replaced by ``new`` (which must occur)."""
    text = (EXPLICIT / "3-upu.yaml").read_text(encoding="utf-8")
    assert old in text, old
    return text.replace(old, new, count)


def parametric(old: str, new: str) -> str:
    """robots/3-upu.yaml (parametric) with ``old`` replaced by ``new`` (which must occur)."""
    text = UPU.read_text(encoding="utf-8")
    assert old in text, old
    return text.replace(old, new, 1)


def many_legs(n: int) -> str:
    """A robot file of ``n`` copies of the 3-UPU's first leg, renamed."""
    text = (EXPLICIT / "3-upu.yaml").read_text(encoding="utf-8")
    head, _, legs = text.partition("legs:\n")
    first = legs.split("  - name: leg2")[0]
    names = ("leg1", "U1b", "P1", "U1p")
    copies = []
    for k in range(n):
        leg = first
        for name in names:
            leg = leg.replace(name, name.replace("1", f"_{k}_"))
        copies.append(leg)
    return head + "legs:\n" + "".join(copies)


def delta(old: str, new: str) -> str:
    """The Delta-linear's explicit file with ``old`` replaced by ``new`` (which must occur)."""
    text = (EXPLICIT / "delta-linear.yaml").read_text(encoding="utf-8")
    assert old in text, old
    return text.replace(old, new, 1)


def design(**fields: str) -> str:
    lines = ["robot: robot.yaml", "workspace:", "  z: [0.3, 0.4, 3]"]
    lines += [f"{k}: {v}" for k, v in fields.items()]
    return "\n".join(lines) + "\n"


def urdf_robot(old: str, new: str) -> dict[str, str]:
    """tests/data/upu-urdf.yaml and its URDF files, with ``old`` replaced in upu.urdf."""
    text = (DATA / "urdf" / "upu.urdf").read_text(encoding="utf-8")
    assert old in text, old
    return {
        "robot.yaml": (DATA / "upu-urdf.yaml").read_text(encoding="utf-8"),
        "urdf/upu.urdf": text.replace(old, new, 1),
        "urdf/upu_leg3.urdf": (DATA / "urdf" / "upu_leg3.urdf").read_text(encoding="utf-8"),
    }


@dataclass(frozen=True)
class Case:
    id: str
    args: list[str]  # "{dir}" is the case's folder, "{upu}" robots/3-upu.yaml
    says: list[str]  # fragments of the one stderr line
    files: dict[str, str | bytes | Callable[[], str]] = field(default_factory=dict)


ROBOT = ["check", "{dir}/robot.yaml"]
MJCF_KNEE = ["check", "tests/data/pinocchio/closed_chain.xml", "--base", "left-hip-pitch"]
MJCF_KNEE += ["--platform", "left-tarsus"]
PLOT_2D = ["scan", "{upu}", "--range", "x=0:0.1:3", "--range", "y=0:0.1:3", "--plot"]

CASES = [
    # --- memory and time -------------------------------------------------------------
    Case("alias-bomb-robot", ROBOT, ["robot.yaml", "YAML nodes"], {"robot.yaml": billion_laughs}),
    Case(
        "alias-bomb-poses",
        ["check", "{upu}", "--poses", "{dir}/poses.yaml"],
        ["poses.yaml", "YAML nodes"],
        {"poses.yaml": billion_laughs},
    ),
    Case(
        "alias-bomb-design",
        ["gate", "{dir}/d.yaml"],
        ["d.yaml", "YAML nodes"],
        {"d.yaml": billion_laughs},
    ),
    Case("dev-zero-robot", ["check", "/dev/zero"], ["/dev/zero", "MiB"]),
    Case("dev-urandom-robot", ["check", "/dev/urandom"], ["/dev/urandom"]),
    Case(
        "dev-zero-poses", ["check", "{upu}", "--poses", "/dev/zero"], ["/dev/zero", "longer than"]
    ),
    Case("dev-zero-design", ["gate", "/dev/zero"], ["/dev/zero", "MiB"]),
    Case("binary-robot", ["check", sys.executable], [sys.executable, "not UTF-8 text"]),
    Case("missing-robot", ["check", "{dir}/none.yaml"], ["none.yaml", "no such robot file"]),
    Case("directory-robot", ["check", "{dir}"], ["is a directory"]),
    Case(
        "binary-poses",
        ["check", "{upu}", "--poses", "{dir}/p.csv"],
        ["p.csv:1", "not UTF-8 text (byte 5 of the line, 0xff)"],
        # In the header: the whole file is refused. (A bad row is an invalid row, the
        # others analysed: tests/test_batch_rows.py.)
        {"p.csv": b"x,y,\xff\xfe\x00\n0,0,0.35\n"},
    ),
    Case("deep-nesting", ROBOT, ["robot.yaml", "nested"], {"robot.yaml": "[" * 1000 + "]" * 1000}),
    Case("many-legs", ROBOT, ["robot.yaml", "legs"], {"robot.yaml": lambda: many_legs(5000)}),
    # --- numbers in robot files ----------------------------------------------------
    Case(
        "duplicate-key",
        ROBOT,
        ["robot.yaml:16", "'name' given twice"],
        {"robot.yaml": lambda: upu("name: 3-UPU (Tsai)\n", "name: 3-UPU (Tsai)\nname: again\n")},
    ),
    Case(
        "length-scale-inf",
        ROBOT,
        ["robot.yaml", "length_scale", "inf"],
        {"robot.yaml": lambda: upu("length_scale: 0.3", "length_scale: .inf")},
    ),
    Case(
        "length-scale-nan",
        ROBOT,
        ["robot.yaml", "length_scale", "nan"],
        {"robot.yaml": lambda: upu("length_scale: 0.3", "length_scale: .nan")},
    ),
    Case(
        "axis-overflow",
        ROBOT,
        ["robot.yaml", "leg 'leg1'", "joint 'P1'", "axis", "1e+308"],
        {
            "robot.yaml": lambda: upu(
                "axis: [-0.393919298579, 0, 0.919145030018]", "axis: [1e308, 1e308, 1e308]"
            )
        },
    ),
    Case(
        "point-overflow",
        ROBOT,
        ["robot.yaml", "leg 'leg1'", "joint 'U1b'", "point", "1e+308"],
        {"robot.yaml": lambda: upu("point: [0.3, 0, 0]", "point: [1e308, 0, 0]")},
    ),
    Case(
        "home-overflow",
        ROBOT,
        ["robot.yaml", "home", "z", "1e+308"],
        {"robot.yaml": lambda: upu("z: 0.35}", "z: 1e308}")},
    ),
    Case(
        "helical-pitch-nan",
        ROBOT,
        ["robot.yaml", "joint 'P1'", "pitch", "nan"],
        {
            "robot.yaml": lambda: upu(
                "type: P, point: [0.3, 0, 0]", "type: H, pitch: .nan, point: [0.3, 0, 0]"
            )
        },
    ),
    Case(
        "rod-length-nan",
        ROBOT,
        ["robot.yaml", "joint 'SS11'", "length", "nan"],
        {"robot.yaml": lambda: delta("length: 0.3}", "length: .nan}")},
    ),
    Case(
        "yaml-underscore-number",
        ROBOT,
        ["robot.yaml", "length_scale", "0_3"],
        {"robot.yaml": lambda: upu("length_scale: 0.3", "length_scale: 0_3")},
    ),
    Case(
        "home-nan",
        ROBOT,
        ["robot.yaml", "home", "z", "nan"],
        {"robot.yaml": lambda: upu("z: 0.35}", "z: .nan}")},
    ),
    Case(
        "urdf-origin-overflow",
        ROBOT,
        ["upu.urdf", "U1b_1", "origin", "1e309"],
        urdf_robot('xyz="0.3 0 0"', 'xyz="1e309 0 0"'),
    ),
    Case(
        "urdf-nan-limit",
        ROBOT,
        ["upu.urdf", "limit", "nan"],
        urdf_robot('lower="-0.2"', 'lower="nan"'),
    ),
    # --- numbers on the command line and in design files ---------------------------
    Case("margin-nan", ["check", "{upu}", "--margin", "nan"], ["--margin", "nan"]),
    Case("margin-word", ["check", "{upu}", "--margin", "abc"], ["--margin", "abc"]),
    Case("tolerance-inf", ["check", "{upu}", "--tolerance", "inf"], ["--tolerance", "inf"]),
    Case(
        "design-margin-nan",
        ["gate", "{dir}/d.yaml"],
        ["d.yaml", "margin", "nan"],
        {"d.yaml": design(margin=".nan"), "robot.yaml": lambda: upu("", "")},
    ),
    Case(
        "design-tolerance-overflow",
        ["gate", "{dir}/d.yaml"],
        ["d.yaml", "tolerance", "1e+308"],
        {"d.yaml": design(tolerance="1e308"), "robot.yaml": lambda: upu("", "")},
    ),
    # --- malformed poses -----------------------------------------------------------
    Case("pose-count", ["check", "{upu}", "--pose", "0.02,-0.01"], ["0.02,-0.01", "2 values"]),
    Case("pose-nan", ["check", "{upu}", "--pose", "nan,0,0.3"], ["nan"]),
    Case("pose-words", ["check", "{upu}", "--pose", "a,b,c"], ["'a'"]),
    Case("pose-name-twice", ["check", "{upu}", "--pose", "x=0.01,x=0.02"], ["x", "twice"]),
    Case("pose-underscore", ["check", "{upu}", "--pose", "0_3,0,0.3"], ["0_3"]),
    Case("pose-overflow", ["check", "{upu}", "--pose", "1e308,0,0.3"], ["1e308"]),
    Case("actuators-count", ["check", "{upu}", "--actuators", "0.1"], ["0.1", "1 values"]),
    Case("explain-pose-words", ["explain", "{upu}", "--pose", "a,b,c"], ["'a'"]),
    Case(
        "poses-unknown-column",
        ["check", "{upu}", "--poses", "{dir}/p.csv"],
        ["p.csv", "'w'"],
        {"p.csv": "x,w\n0,0\n"},
    ),
    Case("poses-missing", ["check", "{upu}", "--poses", "{dir}/none.csv"], ["none.csv"]),
    Case("range-count-word", ["scan", "{upu}", "--range", "z=0.3:0.4:ten"], ["z=0.3:0.4:ten"]),
    Case("range-count-zero", ["scan", "{upu}", "--range", "z=0.3:0.4:0"], ["z=0.3:0.4:0"]),
    Case("range-bound-nan", ["scan", "{upu}", "--range", "z=nan:0.4:3"], ["nan"]),
    # --- outputs -------------------------------------------------------------------
    Case(
        "plot-missing-folder",
        [*PLOT_2D, "{dir}/no/m.png"],
        ["no/m.png"],
    ),
    Case(
        "plot-extension",
        [*PLOT_2D, "{dir}/m.txt"],
        ["m.txt"],
    ),
    Case(
        "plot-measure",
        [*PLOT_2D, "{dir}/m.png", "--plot-measure", "volume"],
        ["volume"],
    ),
    Case(
        "plot-one-pose",
        ["scan", "{upu}", "--range", "x=0:0.1:1", "--range", "y=0:0.1:1", "--plot", "{dir}/m.png"],
        ["--plot", "one value"],
    ),
    Case(
        "plot-too-large",
        [
            "scan",
            "{upu}",
            "--range",
            "x=0:0.1:2049",
            "--range",
            "y=0:0.1:3",
            "--plot",
            "{dir}/m.png",
        ],
        ["--plot", "2049 values", "at most 2048"],
    ),
    Case(
        "out-unwritable",
        ["scan", "{upu}", "--range", "z=0.3:0.4:3", "--out", "/proc/rows.csv"],
        ["/proc/rows.csv"],
    ),
    Case(
        "out-missing-folder",
        ["scan", "{upu}", "--range", "z=0.3:0.4:3", "--out", "{dir}/no/r.csv"],
        ["no/r.csv"],
    ),
    Case(
        "huge-value-in-message",
        ROBOT,
        ["robot.yaml", "name", "expected string", "..."],
        {"robot.yaml": lambda: upu("name: 3-UPU (Tsai)", "name: [" + "1, " * 50_000 + "1]")},
    ),
    Case(
        "huge-range-count",
        ["scan", "{upu}", "--range", "z=0.3:0.4:" + "9" * 5000],
        ["range", "[…]", "more than 1e+15 poses"],
    ),
    Case(
        "actuated-without-base",
        # Without --base, --actuated is only for a file that declares no actuators.
        ["check", "docs/examples/5bar_linkage/robot.urdf", "--actuated", "mot1"],
        ["--actuated", "declares mot1, mot2", "--base"],
    ),
    Case(
        "actuated-unknown-joint",
        [*MJCF_KNEE, "--actuated", "nope"],
        ["closed_chain.xml", "--actuated", "'nope'"],
    ),
    Case("unknown-option", ["check", "{upu}", "--frobnicate"], ["--frobnicate"]),
]

# --- expressions, parameters and patterns (docs/parameters.md; issue #13) -------------
LENGTH = "length_scale: a"
CASES += [
    Case(
        "expr-very-long",
        ROBOT,
        ["robot.yaml:32", "length_scale", "'a+a+a", "longer than 1000 characters (100001)"],
        {"robot.yaml": lambda: parametric(LENGTH, "length_scale: " + "a+" * 50_000 + "a")},
    ),
    Case(
        "expr-many-parentheses",
        ROBOT,
        ["robot.yaml:32", "length_scale", "too many nested parentheses"],
        {"robot.yaml": lambda: parametric(LENGTH, f"length_scale: {'(' * 300}a{')' * 300}")},
    ),
    Case(
        "expr-deeply-nested",
        ROBOT,
        ["robot.yaml:32", "length_scale", "'sin(sin(", "nested deeper than 40 levels"],
        {"robot.yaml": lambda: parametric(LENGTH, f"length_scale: {'sin(' * 150}a{')' * 150}")},
    ),
    Case(
        "expr-power-tower",
        ROBOT,
        ["robot.yaml:32", "length_scale", "'9**9**9'", "9 ** 9 ** 9 is larger in magnitude"],
        {"robot.yaml": lambda: parametric(LENGTH, "length_scale: 9**9**9")},
    ),
    Case(
        "expr-huge-power",
        ROBOT,
        ["robot.yaml:32", "length_scale", "10 ** 400 is larger in magnitude than 1e+09"],
        {"robot.yaml": lambda: parametric(LENGTH, "length_scale: 10**400")},
    ),
    Case(
        "expr-division-by-zero",
        ROBOT,
        ["robot.yaml:30", "define, u2", "division by zero in cross(u1, s) / (a - 0.3)"],
        {"robot.yaml": lambda: parametric("cross(u1, s) ", "cross(u1, s) / (a - 0.3) ")},
    ),
    Case(
        "expr-undefined-name",
        ROBOT,
        ["robot.yaml:39", "leg 'leg1', joint 'P1', point", "undefined name 'C'"],
        {"robot.yaml": lambda: parametric("point: A, axis: s", "point: C, axis: s")},
    ),
    Case(
        "expr-wrong-vector-length",
        ROBOT,
        ["robot.yaml:26", "define, A", "a vector has 3 components, got 2"],
        {"robot.yaml": lambda: parametric("A: [a, 0, 0]", "A: [a, 0]")},
    ),
    Case(
        "expr-vector-for-a-number",
        ROBOT,
        ["robot.yaml:32", "length_scale", "expected a number, got a vector"],
        {"robot.yaml": lambda: parametric(LENGTH, "length_scale: B")},
    ),
    Case(
        "expr-sqrt-negative",
        ROBOT,
        ["robot.yaml:29", "define, s", "sqrt of a negative number, -0.7"],
        {"robot.yaml": lambda: parametric("normalize(B - A)", "normalize(B - A) * sqrt(a - 1)")},
    ),
    Case(
        "expr-python-escape",
        ROBOT,
        ["robot.yaml:32", "length_scale", "an attribute (a.b) is not allowed"],
        {"robot.yaml": lambda: parametric(LENGTH, "length_scale: a.__class__")},
    ),
    Case(
        "pattern-a-billion-copies",
        ROBOT,
        ["robot.yaml:34", "repeat, count", "1000000000 legs", "at most 64"],
        {"robot.yaml": lambda: parametric("{count: 3}", "{count: 1000000000}")},
    ),
    Case(
        "name-defined-twice",
        ROBOT,
        ["robot.yaml:31", "define, a", "'a' is defined twice (already a parameter)"],
        {"robot.yaml": lambda: parametric("  u2: cross(u1, s)", "  u2: cross(u1, s)\n  a: 1")},
    ),
    Case(
        "name-given-twice-in-yaml",
        ROBOT,
        ["robot.yaml:31", "'u1' given twice"],
        {"robot.yaml": lambda: parametric("  u2: cross(u1, s)", "  u2: cross(u1, s)\n  u1: 1")},
    ),
    Case(
        "name-forward-reference",
        ROBOT,
        ["robot.yaml:26", "define, A", "undefined name 'B' (it is defined later, at line 27"],
        {"robot.yaml": lambda: parametric("A: [a, 0, 0]", "A: B - [b - a, 0, h]")},
    ),
    Case(
        "name-recursive",
        ROBOT,
        ["robot.yaml:26", "define, A", "undefined name 'A'"],
        {"robot.yaml": lambda: parametric("A: [a, 0, 0]", "A: A + [1, 0, 0]")},
    ),
    Case("set-malformed", ["check", "{upu}", "--set", "b"], ["--set 'b'", "NAME=VALUE"]),
    Case(
        "set-unknown-parameter",
        ["check", "{upu}", "--set", "bb=0.1"],
        ["3-upu.yaml:21", "cannot set 'bb'", "did you mean 'b'?"],
    ),
    Case(
        "set-huge-value",
        ["scan", "{upu}", "--range", "z=0.3:0.4:3", "--set", "b=1e308"],
        ["--set b", "1e308", "larger in magnitude"],
    ),
    Case(
        "set-explicit-file",
        ["explain", "{dir}/robot.yaml", "--set", "a=1"],
        ["robot.yaml:1", "no 'parameters' block"],
        {"robot.yaml": lambda: upu("", "")},
    ),
    Case(
        "set-closed-loop-file",
        ["check", "docs/examples/5bar_linkage/robot.urdf", "--set", "a=1"],
        ["--set", "robot.urdf", "closed-loop file"],
    ),
    Case(
        "set-design-nan",
        ["gate", "{dir}/d.yaml"],
        ["d.yaml", "set.b", "nan"],
        {"d.yaml": design(set="{b: .nan}"), "robot.yaml": lambda: parametric("", "")},
    ),
]

# --- closed-loop files (URDF + loop sidecar, MJCF; issue #12) ------------------------
FIVEBAR = ROOT / "docs" / "examples" / "5bar_linkage"
MJCF = DATA / "pinocchio" / "closed_chain.xml"
LOOP = ["check", "{dir}/robot.urdf"]


def fivebar(sidecar: str | None = None, old: str = "", new: str = "") -> dict[str, str]:
    """Gepetto's 5-bar (URDF with ``old`` replaced by ``new``) and its sidecar (or
    ``sidecar``)."""
    text = (FIVEBAR / "robot.urdf").read_text(encoding="utf-8")
    assert old in text, old
    return {
        "robot.urdf": text.replace(old, new, 1) if old else text,
        "robot.yaml": sidecar or (FIVEBAR / "robot.yaml").read_text(encoding="utf-8"),
    }


def mjcf(old: str, new: str) -> str:
    text = MJCF.read_text(encoding="utf-8")
    assert old in text, old
    return text.replace(old, new, 1)


SIDE = "closed_loop: [['closedloop1_A', 'closedloop1_B']]\nname_mot: ['mot1', 'mot2']\n"

CASES += [
    Case("loop-sidecar-alias-bomb", LOOP, ["robot.yaml", "YAML nodes"], fivebar(billion_laughs())),
    Case(
        "loop-sidecar-nan-type",
        LOOP,
        ["robot.yaml", "type[1]", "nan"],
        fivebar(SIDE + "type: [.nan]\n"),
    ),
    Case(
        "loop-sidecar-huge-frame",
        LOOP,
        ["robot.yaml", "closed_loop[1]", "1e+308"],
        fivebar("closed_loop: [['closedloop1_A', 1e308]]\n"),
    ),
    Case(
        "loop-sidecar-100000-loops",
        LOOP,
        ["robot.yaml", "closed_loop", "100000 loops", "at most 256"],
        fivebar(
            "closed_loop: [" + ", ".join(["[closedloop1_A, closedloop1_B]"] * 100_000) + "]\n"
        ),
    ),
    Case(
        "loop-urdf-nan-joint-origin",
        LOOP,
        ["robot.urdf", "closedloop1_A", "origin", "nan"],
        fivebar(None, '<origin xyz="2.7755575615628913511e-17 -0.46', '<origin xyz="nan -0.46'),
    ),
    Case(
        "loop-urdf-nan-inertial-origin",
        LOOP,
        ["robot.urdf", "<origin xyz>", "nan"],
        fivebar(None, 'xyz="0.050000000000000009714', 'xyz="nan'),
    ),
    Case(
        "loop-urdf-huge-mass",
        LOOP,
        ["robot.urdf", "<mass value>", "1e308"],
        fivebar(None, '<mass value="90.55799165500025083"', '<mass value="1e308"'),
    ),
    Case("loop-mjcf-empty", ["check", "{dir}/m.xml"], ["m.xml", "not valid XML"], {"m.xml": ""}),
    Case(
        "loop-mjcf-binary",
        ["check", "{dir}/m.xml"],
        ["m.xml", "not UTF-8"],
        {"m.xml": bytes(range(256)) * 64},
    ),
    Case(
        "loop-mjcf-huge",
        ["check", "{dir}/m.xml"],
        ["m.xml", "MiB"],
        {"m.xml": lambda: "<mujoco>" + " " * (9 * 1024 * 1024) + "</mujoco>"},
    ),
    Case(
        "loop-mjcf-nan-pos",
        ["check", "{dir}/m.xml"],
        ["m.xml", "<body", "pos", "nan"],
        {"m.xml": lambda: mjcf('pos="', 'pos="nan ')},
    ),
    Case(
        "loop-xacro",
        ["check", "{dir}/robot.xacro"],
        ["robot.xacro", "xacro"],
        {"robot.xacro": "<robot name='r'/>"},
    ),
    Case(
        "loop-sidecar-is-a-directory",
        [*LOOP, "--loops", "{dir}"],
        ["is a directory", "loop sidecar"],
        fivebar(),
    ),
    Case(
        "loop-configuration-nan",
        [*LOOP, "--configuration", "mot1=nan"],
        ["--configuration", "mot1", "nan"],
        fivebar(),
    ),
    Case(
        "loop-configuration-unknown-joint",
        [*LOOP, "--configuration", "a=1"],
        ["--configuration", "unknown name 'a'"],
        fivebar(),
    ),
    Case(
        "loop-configuration-twice",
        [*LOOP, "--configuration", "mot1=0.1,mot1=0.2"],
        ["--configuration", "mot1", "twice"],
        fivebar(),
    ),
    Case(
        "loop-actuators-unknown",
        [*LOOP, "--actuators", "mot3=0.1"],
        ["--actuators", "unknown name 'mot3'", "mot1, mot2"],
        fivebar(),
    ),
    Case(
        "loop-actuators-not-closing",
        [*LOOP, "--actuators", "mot1=1.5,mot2=-1.5"],
        ["robot.urdf", "no closed configuration", "mot1=1.5"],
        fivebar(),
    ),
]

# --- closed-loop maps and --actuated on scan, explain and gate -----------------------
KNEE_XML = ROOT / "docs" / "examples" / "cassie-mjcf" / "closed_chain.xml"
KNEE_OPTIONS = ["--base", "left-hip-pitch", "--platform", "left-tarsus"]
LOOP_GRID = ["scan", "{dir}/robot.urdf", "--range", "mot1=0:0.1:3"]
KNEE_SCAN = ["scan", str(KNEE_XML), *KNEE_OPTIONS, "--range", "left-knee=-1:-0.9:2"]


ROOTED = ["--root", str(ROOT)]  # the designs below name files of the repository by absolute path


def knee_design(**fields: str) -> str:
    lines = [f"robot: {KNEE_XML}", "workspace:", "  left-knee: [-1.2, -0.6, 3]"]
    lines += [f"{k}: {v}" for k, v in fields.items()]
    return "\n".join(lines) + "\n"


CASES += [
    Case(
        "loop-plot-one-axis",
        [*LOOP_GRID, "--plot", "{dir}/m.png"],
        ["--plot", "2-D scan", "two --range"],
        fivebar(),
    ),
    Case(
        "loop-plot-too-large",
        [*LOOP_GRID, "--range", "mot2=0:0.1:2049", "--plot", "{dir}/m.png"],
        ["--plot", "mot2", "2049 values", "at most 2048"],
        fivebar(),
    ),
    Case(
        "loop-plot-bad-format",
        [*LOOP_GRID, "--range", "mot2=0:0.1:3", "--plot", "{dir}/m.bmp"],
        ["--plot", "m.bmp", ".bmp"],
        fivebar(),
    ),
    Case(
        "loop-plot-measure-unknown",
        [*LOOP_GRID, "--range", "mot2=0:0.1:3", "--plot", "{dir}/m.png", "--plot-measure", "x"],
        ["--plot-measure x", "sigma_ratio", "log-sigma"],
        fivebar(),
    ),
    Case(
        "loop-scan-actuated-unknown",
        [*KNEE_SCAN, "--actuated", "left-kne"],
        ["closed_chain.xml", "--actuated", "'left-kne'", "did you mean 'left-knee'"],
    ),
    Case(
        "loop-explain-actuated-unknown",
        ["explain", str(KNEE_XML), *KNEE_OPTIONS, "--actuated", "left-kne"],
        ["closed_chain.xml", "--actuated", "'left-kne'", "did you mean 'left-knee'"],
    ),
    Case(
        "loop-scan-actuated-empty",
        [*KNEE_SCAN, "--actuated", ","],
        ["--actuated", "names no joint"],
    ),
    Case(
        "robot-scan-actuated",
        ["scan", "{upu}", "--range", "z=0.3:0.4:2", "--actuated", "P1"],
        ["--actuated P1", "closed-loop files"],
    ),
    Case(
        "loop-gate-actuated-unknown",
        ["gate", "{dir}/d.yaml", *ROOTED],
        ["d.yaml", "actuated", "'nope'", "closed_chain.xml"],
        {
            "d.yaml": lambda: knee_design(
                base="left-hip-pitch", platform="left-tarsus", actuated="[nope]"
            )
        },
    ),
    Case(
        "loop-gate-actuated-not-a-list",
        ["gate", "{dir}/d.yaml", *ROOTED],
        ["d.yaml", "actuated", "not of type 'array'"],
        {"d.yaml": lambda: knee_design(base="left-hip-pitch", actuated="left-knee")},
    ),
    Case(
        "loop-gate-platform-unknown",
        ["gate", "{dir}/d.yaml", *ROOTED],
        ["d.yaml", "platform", "no link 'left-tarsu'", "did you mean 'left-tarsus'"],
        {"d.yaml": lambda: knee_design(platform="left-tarsu", actuated="[left-knee]")},
    ),
    Case(
        "robot-gate-actuated",
        ["gate", "{dir}/d.yaml", *ROOTED],
        ["d.yaml", "actuated", "closed-loop robot files"],
        {"d.yaml": lambda: f"robot: {UPU}\nactuated: [P1]\nworkspace: {{z: [0.3, 0.4, 2]}}\n"},
    ),
]

# --- mechanism files (a gcasing YAML naming a closed-loop file; issue #12) -------------
MECH = ["check", "{dir}/m.yaml"]


def mechanism(text: str) -> dict[str, str]:
    """Gepetto's 5-bar and a mechanism file ``m.yaml`` (``text``) naming it."""
    return {**fivebar(), "m.yaml": "urdf: robot.urdf\n" + text}


CASES += [
    Case(
        "mechanism-sidecar-given",
        ["check", "{dir}/robot.yaml"],
        ["robot.yaml", "closed_loop", "loop sidecar", "give the URDF"],
        fivebar(),
    ),
    Case(
        "mechanism-unknown-key",
        MECH,
        ["m.yaml", "'platfrom' was unexpected"],
        mechanism("platfrom: rod_2\n"),
    ),
    Case(
        "mechanism-missing-file",
        ["check", "{dir}/m.yaml"],
        ["none.urdf"],
        {"m.yaml": "urdf: none.urdf\n"},
    ),
    Case(
        "mechanism-point-unknown",
        MECH,
        ["robot.urdf", "platform_point", "'closedloop1_D'", "did you mean"],
        mechanism("platform_point: closedloop1_D\n"),
    ),
    Case(
        "mechanism-point-off-platform",
        MECH,
        ["robot.urdf", "platform_point", "'closedloop1_B'", "not on platform 'rod_2'"],
        mechanism("platform_point: closedloop1_B\n"),
    ),
    Case(
        "mechanism-task-not-determining",
        MECH,
        ["robot.urdf", "task", "[y, z]", "does not determine the platform's motion"],
        mechanism("task: [y, z]\n"),
    ),
    Case(
        "mechanism-configuration-unknown-joint",
        MECH,
        ["m.yaml", "configuration.mot3", "no joint coordinate 'mot3'", "did you mean"],
        mechanism("configuration: {mot3: 0.1}\n"),
    ),
    Case(
        "mechanism-configuration-nan",
        MECH,
        ["m.yaml", "configuration.mot1", "nan"],
        mechanism("configuration: {mot1: .nan}\n"),
    ),
    Case(
        "mechanism-alias-bomb",
        MECH,
        ["m.yaml", "YAML nodes"],
        {**fivebar(), "m.yaml": "urdf: robot.urdf\n" + billion_laughs()},
    ),
]

# --- design sweeps (issue #13) ---------------------------------------------------------
SWEEP = ["sweep", "{dir}/s.yaml", "--workers", "1", *ROOTED]


def sweep(body: str) -> dict[str, str]:
    """A sweep file ``s.yaml`` of the shipped (parametric) 3-UPU with ``body``."""
    return {"s.yaml": f"robot: {UPU}\n" + body}


CASES += [
    Case("sweep-alias-bomb", SWEEP, ["s.yaml", "YAML nodes"], {"s.yaml": billion_laughs}),
    Case(
        "sweep-huge-sample",
        SWEEP,
        ["s.yaml", "sample.count", "1000000000"],
        sweep(
            "parameters: {a: [0.2, 0.4]}\nsample: {method: lhs, count: 1000000000, seed: 1}\n"
            "workspace: {x: [0, 0.1, 2]}\n"
        ),
    ),
    Case(
        "sweep-designs-times-poses",
        SWEEP,
        ["s.yaml", "10000", "poses"],
        sweep(
            "parameters: {a: [0.2, 0.4, 10000]}\n"
            "workspace: {x: [0, 0.1, 10000], y: [0, 0.1, 10000], z: [0.3, 0.4, 100]}\n"
        ),
    ),
    Case(
        "sweep-unknown-parameter",
        SWEEP,
        ["3-upu.yaml", "'c'"],
        sweep("parameters: {c: [0.2, 0.4, 2]}\nworkspace: {x: [0, 0.1, 2]}\n"),
    ),
    Case(
        "sweep-nan-range",
        SWEEP,
        ["s.yaml", "parameters.a", "nan"],
        sweep("parameters: {a: [.nan, 0.4, 2]}\nworkspace: {x: [0, 0.1, 2]}\n"),
    ),
]


def declared(name: str, motion: str) -> str:
    """The explicit ``name`` robot file with ``motion: <motion>`` after its task."""
    text = (EXPLICIT / f"{name}.yaml").read_text(encoding="utf-8")
    head, task, rest = text.partition("\ntask:")
    line, newline, tail = rest.partition("\n")
    return head + task + line + newline + f"motion: {motion}\n" + tail


def redeclared(text: str, old: str, new: str) -> str:
    """``text`` with its first ``old`` replaced by ``new`` (which must be there)."""
    assert old in text
    return text.replace(old, new, 1)


SMG = (ROBOTS_DIR / "mcgill-smg.yaml").read_text(encoding="utf-8")  # an explicit file

CASES += [
    # A declared motion the legs do not allow: the Gough–Stewart's UPS legs constrain
    # nothing; the 3-UPU's three couples leave no rotation about z.
    Case(
        "motion-false-translational",
        ROBOT,
        ["robot.yaml", "motion", "translational", "none", "couples of rank 0"],
        {
            "robot.yaml": redeclared(
                declared("gough-stewart", "translational"),
                "task: [x, y, z, rx, ry, rz]",
                "task: [x, y, z]",
            )
        },
    ),
    Case(
        "motion-false-schoenflies",
        ROBOT,
        ["robot.yaml", "motion", "schoenflies", "3 couples", "couples of rank 3"],
        {
            "robot.yaml": redeclared(
                (EXPLICIT / "3-upu.yaml").read_text(encoding="utf-8"),
                "motion: translational",
                "motion: schoenflies",
            )
        },
    ),
    # A task listing what the declared motion keeps at the reference's (the 3-RPS's
    # tilts; the SMG's turn about z), a home pose moving it.
    Case(
        "motion-task-conflict",
        ROBOT,
        ["robot.yaml", "task", "'rx'", "'translational'"],
        {"robot.yaml": declared("3-rps", "translational")},
    ),
    Case(
        "motion-task-conflict-rz",
        ROBOT,
        ["robot.yaml", "task", "'rz'", "'translational'"],
        {"robot.yaml": redeclared(SMG, "motion: schoenflies", "motion: translational")},
    ),
    Case(
        "motion-home-conflict",
        ROBOT,
        ["robot.yaml", "home, rx", "0.1", "'schoenflies'", "reference's 0"],
        {
            "robot.yaml": redeclared(
                SMG,
                "home: {x: 0, y: 0.3, z: 0.1, rz: 0}",
                "home: {x: 0, y: 0.3, z: 0.1, rx: 0.1, rz: 0}\nreference: {x: 0, y: 0.3, z: 0.1}",
            )
        },
    ),
    Case(
        "motion-unknown-kind",
        ROBOT,
        ["robot.yaml", "motion", "rotational"],
        {"robot.yaml": declared("gough-stewart", "rotational")},
    ),
]

# The subprocess: run each case through the console script's entry point, in-process,
# and print one JSON line per case.
DRIVER = r"""
import contextlib, io, json, resource, sys, time
from importlib.metadata import entry_points

(entry,) = entry_points(group="console_scripts", name="gcasing")
main = entry.load()
for line in sys.stdin:
    case = json.loads(line)
    out, err = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    sys.argv = ["gcasing", *case["args"]]
    code = None
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            result = main()
        code = result if isinstance(result, int) else 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException as exc:  # recorded, so the test names the case that escaped
        code = f"{type(exc).__name__}: {exc}"
    print(json.dumps({
        "id": case["id"], "code": code, "stderr": err.getvalue(),
        "seconds": time.perf_counter() - start,
        "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }), flush=True)
"""


def _write(folder: Path, files: dict[str, str | bytes | Callable[[], str]]) -> None:
    for name, content in files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        value = content() if callable(content) else content
        if isinstance(value, bytes):
            path.write_bytes(value)
        else:
            path.write_text(value, encoding="utf-8")


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, object]]:
    root = tmp_path_factory.mktemp("hostile")
    requests = []
    for case in CASES:
        folder = root / case.id
        folder.mkdir()
        _write(folder, case.files)
        args = [a.replace("{dir}", str(folder)).replace("{upu}", str(UPU)) for a in case.args]
        requests.append(json.dumps({"id": case.id, "args": args}))

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))

    done = subprocess.run(
        [sys.executable, "-c", DRIVER],
        input="\n".join(requests) + "\n",
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=SECONDS * len(CASES),
        preexec_fn=limit,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return {r["id"]: r for r in map(json.loads, done.stdout.splitlines())}


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_input_is_one_line_and_exit_2(
    case: Case, outcomes: dict[str, dict[str, object]]
) -> None:
    got = outcomes[case.id]
    stderr = str(got["stderr"])
    assert got["code"] == 2, (got["code"], stderr)
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("gcasing: "), lines[0]
    assert "Traceback" not in stderr
    assert not re.search(r"\b\w+(Error|Exception)\b", lines[0]), lines[0]  # no class names
    missing = [s for s in case.says if s.lower() not in lines[0].lower()]
    assert not missing, (missing, lines[0])
    assert float(str(got["seconds"])) < SECONDS, got["seconds"]


def test_the_corpus_stays_within_memory(outcomes: dict[str, dict[str, object]]) -> None:
    # Every case ran in one process under a 3 GB address-space limit (MemoryError would
    # have been recorded as its exit code); the peak resident size says how far below.
    peak = max(float(str(o["max_rss_mb"])) for o in outcomes.values())
    assert peak < 1500, peak
    assert set(outcomes) == {c.id for c in CASES}

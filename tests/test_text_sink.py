"""The one text sink for untrusted strings (issue #23 item 1).

First :func:`gcasing.text.shown` itself, with Hypothesis over every code point; then a
corpus generated here: bundled robots (a YAML robot, a URDF closed-loop file with its
loop sidecar and a mechanism file, an MJCF closed-loop file) whose names, notes and
file names carry hostile text (line breaks followed by forged workflow commands, ESC
and an OSC-8 hyperlink, bidi overrides, U+2028, rich markup, emoji codes, mathtext),
run through every command and format in-process. No output line, on stdout or stderr,
may hold a raw non-printable character or start with ``::`` or ``##[``, except
gcasing's own annotation lines of ``--format github``, whose fields carry the text
escaped; JSON must parse and give the true names back; the table shows the name as
:func:`shown` spells it (no markup or emoji interpreted).
"""

from __future__ import annotations

import ast
import json
import re
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.text import json_text, shown

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
# A workflow command as the runners read a line: "::" starting it after spaces (GitHub
# Actions), "##[" (its first form) or "##vso[" (Azure Pipelines) anywhere in it.
ANYWHERE = re.compile(r"##(\[|vso\[)", re.IGNORECASE)


def _command(line: str) -> bool:
    return line.lstrip(" ").startswith("::") or ANYWHERE.search(line) is not None


# --- the function ------------------------------------------------------------------------

EVERY_CODE_POINT = st.characters(exclude_categories=())  # surrogates included
PRINTABLE = st.characters(exclude_categories=("C", "Z")) | st.just(" ")


def _one_printable_line(text: str) -> None:
    assert text.isprintable(), repr(text)
    assert len(text.splitlines()) <= 1, repr(text)
    assert not _command(text), repr(text)


@given(st.text(EVERY_CODE_POINT))
def test_shown_is_one_printable_line(value: str) -> None:
    _one_printable_line(shown(value))


@given(st.text(EVERY_CODE_POINT), st.integers(min_value=1, max_value=40))
def test_shown_cut_is_one_printable_line_of_at_most_limit(value: str, limit: int) -> None:
    text = shown(value, limit=limit)
    _one_printable_line(text)
    assert len(text) <= limit
    if len(shown(value)) <= limit:
        assert text == shown(value)
    else:
        assert text.endswith("…") and shown(value).startswith(text[:-1])


@given(st.lists(PRINTABLE | st.sampled_from(["::", "##[", "##vso[", "#"])).map("".join))
def test_shown_leaves_printable_text_as_it_is(value: str) -> None:
    text = shown(value)
    assert not _command(text)
    if not _command(value):
        assert text == value
    elif "\\" not in value:
        assert _literal(text) == value  # a defused command: the same text, made inert


def _literal(text: str) -> Any:
    """``text`` read as a Python string literal's body."""
    return ast.literal_eval('"' + text.replace('"', '\\"') + '"')


@given(st.text(EVERY_CODE_POINT.filter(lambda c: c != "\\")))
def test_shown_escapes_as_a_python_literal_spells_it(value: str) -> None:
    # Visible and exact: without backslashes in the value, the escaped text read as a
    # Python string literal is the value again (a defused prefix included).
    assert _literal(shown(value)) == value


COMMANDS = st.sampled_from(["::", "##[", "##vso[", "##VSO[", "#", "\n"])


@given(st.lists(EVERY_CODE_POINT | COMMANDS).map("".join))
def test_json_text_gives_the_string_back_and_holds_no_command(value: str) -> None:
    text = json_text({"name": value, "names": [value, "x" + value]}, indent=2)
    assert json.loads(text) == {"name": value, "names": [value, "x" + value]}
    assert text.isascii()
    for line in text.split("\n"):
        assert line.isprintable() and not _command(line), line


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("leg1\n::error::forged", "leg1\\n::error::forged"),
        ("::stop-commands::tok", "\\x3a:stop-commands::tok"),
        ("  ::error::x", "  \\x3a:error::x"),
        ("a ::error::x", "a ::error::x"),
        ("##[error]x", "\\x23#[error]x"),
        ("ok ###[error] ##VSO[task.setvariable]", "ok #\\x23#[error] \\x23#VSO[task.setvariable]"),
        ("## [x] #[y]", "## [x] #[y]"),
        ("\x1b[31mred", "\\x1b[31mred"),
        ("\x1b]8;;http://x\x1b\\", "\\x1b]8;;http://x\\x1b\\"),
        ("a\u202eb\u2066c", "a\\u202eb\\u2066c"),
        ("a\u2028b\u2029c\x85d", "a\\u2028b\\u2029c\\x85d"),
        ("\x00\x7f\t\r", "\\x00\\x7f\\t\\r"),
        ("\ud800", "\\ud800"),
        ("\U000e0041", "\\U000e0041"),
        (Path("a\nb.yaml"), "a\\nb.yaml"),
        ("plain name (3-UPU) [m]", "plain name (3-UPU) [m]"),
    ],
)
def test_shown_examples(value: Any, expected: str) -> None:
    assert shown(value) == expected


# --- the corpus --------------------------------------------------------------------------

# A name from a file that tries everything: forged commands at its start after spaces
# (the runner trims a line), inside it ("##[", "##vso["), after line breaks (\n, \r,
# U+2028, U+0085), ESC (colour, OSC-8 link), bidi overrides and isolates, DEL, NUL, rich
# markup, an emoji code, matplotlib mathtext.
HOSTILE = (
    "  ::e\n::error::forged\n  ::stop-commands::tok\r##[error]az ##vso[x]v "
    "\x1b[31m \x1b]8;;http://x\x1b\\l\x1b]8;;\x1b\\ \u202e\u2066\u2069 \u2028::error::ls"
    "\x85::error::nel\x7f\x00 [bold]b[/bold] [link=http://x]l[/link] :warning: $\\frac$"
    " ::error::wrap"
)
# XML 1.0 allows no ESC, no NUL and no other C0 character but tab and line breaks.
HOSTILE_XML = (
    "  ::x\n::error::forged\n  ::stop-commands::tok\r##[error]az ##vso[x]v \u202ee\u2066i\u2069 "
    "\u2028::error::ls\x85::error::nel\x7f [bold]b[/bold] :warning: $\\frac$ ::error::wrapped"
)
# A file name: no NUL, no slash.
HOSTILE_FILE = "f\n::error::file\x1b[31m\u202e\u2028[bold]b[red]r"
GITHUB = re.compile(r"::(error|notice) file=[^:\n]*,title=[^:\n]*::[^:\n]*")


def _xml(value: str) -> str:
    """``value`` as an XML attribute's text (line breaks as character references, which
    the parser keeps)."""
    out = value.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
    return out.replace("\n", "&#10;").replace("\r", "&#13;").replace("\x85", "&#133;")


def _yaml(value: str) -> str:
    """``value`` as a YAML double-quoted scalar (JSON's escapes are YAML's)."""
    return json.dumps(value)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The hostile files, in a folder of their own."""
    here = tmp_path_factory.mktemp("sink") / HOSTILE_FILE
    here.mkdir()
    files: dict[str, Path] = {}

    # A YAML robot (Tsai's 3-UPU, explicit): its name, a leg's name and its file name.
    text = (DATA / "explicit" / "3-upu.yaml").read_text(encoding="utf-8")
    text = text.replace("name: 3-UPU (Tsai)", f"name: {_yaml(HOSTILE)}", 1)
    text = text.replace("name: leg1", f"name: {_yaml('leg1' + HOSTILE)}", 1)
    files["robot"] = here / f"{HOSTILE_FILE}.yaml"
    files["robot"].write_text(text, encoding="utf-8")
    files["design"] = here / f"gate{HOSTILE_FILE}.yaml"
    files["design"].write_text(
        f"robot: {_yaml(files['robot'].name)}\n"
        "workspace: {x: [-0.05, 0.05, 3], y: [0, 0, 1], z: [0, 0.35, 2]}\n"
        f"margin: 0.05\nnotes: {_yaml(HOSTILE)}\n",
        encoding="utf-8",
    )
    # A pose file whose bad row quotes file text in its message (a row of the batch).
    files["poses"] = here / f"poses{HOSTILE_FILE}.csv"
    bad = HOSTILE.replace("\n", " ").replace("\r", " ").replace(",", " ").replace("\x00", "")
    files["poses"].write_text(f"x,y,z\n0,0,0.35\n{bad},0,0.35\n", encoding="utf-8")
    # A parametric robot for a sweep (its name; the sweep's file name).
    text = (ROOT / "robots" / "3-upu.yaml").read_text(encoding="utf-8")
    text = text.replace("name: 3-UPU (Tsai)", f"name: {_yaml(HOSTILE)}", 1)
    (here / f"param{HOSTILE_FILE}.yaml").write_text(text, encoding="utf-8")
    files["sweep"] = here / f"sweep{HOSTILE_FILE}.yaml"
    files["sweep"].write_text(
        f"robot: {_yaml(f'param{HOSTILE_FILE}.yaml')}\n"
        "parameters: {a: [0.2, 0.3, 2], b: [0.15, 0.15, 1]}\n"
        "workspace: {x: [0.0, 0.3, 3]}\nmargin: 0.004\n",
        encoding="utf-8",
    )

    # A URDF closed-loop file: <robot name>, an actuated joint's name, its file name; the
    # loop sidecar names the joint; a mechanism file adds a name and notes.
    loops = DATA / "synthetic-loops"
    motor = "mot1" + HOSTILE_XML
    urdf = (loops / "crank_5bar.urdf").read_text(encoding="utf-8")
    urdf = urdf.replace('<robot name="crank_5bar">', f'<robot name="{_xml(HOSTILE_XML)}">')
    urdf = urdf.replace('joint name="mot1"', f'joint name="{_xml(motor)}"')
    # Its range narrower than the scans': the joint's name in "outside the joint ranges".
    head, joint, tail = urdf.partition(f'joint name="{_xml(motor)}"')
    limit = 'lower="-3.14" upper="3.14"'
    urdf = head + joint + tail.replace(limit, 'lower="-0.1" upper="0.1"', 1)
    assert urdf.count(_xml(motor)) == 1
    files["urdf"] = here / f"{HOSTILE_FILE}.urdf"
    files["urdf"].write_text(urdf, encoding="utf-8")
    sidecar = (loops / "crank_5bar.yaml").read_text(encoding="utf-8")
    (here / f"{HOSTILE_FILE}.yaml.loops").write_text(
        sidecar.replace("mot1", _yaml(motor)), encoding="utf-8"
    )
    files["motor"] = Path(motor)
    files["mechanism"] = here / f"mech{HOSTILE_FILE}.yaml"
    files["mechanism"].write_text(
        f"gcasing: 1\nname: {_yaml(HOSTILE)}\nurdf: {_yaml(files['urdf'].name)}\n"
        f"loops: {_yaml(f'{HOSTILE_FILE}.yaml.loops')}\nnotes: {_yaml(HOSTILE)}\n",
        encoding="utf-8",
    )
    files["loop_design"] = here / f"loopgate{HOSTILE_FILE}.yaml"
    files["loop_design"].write_text(
        f"robot: {_yaml(files['mechanism'].name)}\n"
        f"workspace: {{{_yaml(motor)}: [-0.2, 0.2, 3]}}\nmargin: 0.5\n",
        encoding="utf-8",
    )

    # An MJCF closed-loop file: its model's name and its file name.
    mjcf = (ROOT / "docs" / "examples" / "cassie-mjcf" / "closed_chain.xml").read_text(
        encoding="utf-8"
    )
    files["mjcf"] = here / f"{HOSTILE_FILE}.xml"
    files["mjcf"].write_text(
        mjcf.replace('model="cassie"', f'model="{_xml(HOSTILE_XML)}"', 1), encoding="utf-8"
    )
    for extra in (ROOT / "docs" / "examples" / "cassie-mjcf").iterdir():
        if extra.is_dir():
            shutil.copytree(extra, here / extra.name)

    # Bad input whose error line quotes text from the file.
    upu = (DATA / "explicit" / "3-upu.yaml").read_text(encoding="utf-8")
    for key, old, new in (
        ("bad_key", "units: m", f"units: m\n{_yaml(HOSTILE)}: 1"),
        ("bad_value", "units: m", f"units: {_yaml(HOSTILE)}"),
        ("nul", "name: 3-UPU (Tsai)", "name: 3-UPU\x00::error::nul"),
    ):
        files[key] = here / f"{key.replace('_', '')}{HOSTILE_FILE}.yaml"
        files[key].write_text(upu.replace(old, new, 1), encoding="utf-8")
    files["nul_path"] = here / f"nulpath{HOSTILE_FILE}.yaml"  # (argv cannot hold a NUL)
    files["nul_path"].write_text(
        f"robot: {_yaml('a' + HOSTILE + '.yaml')}\nworkspace: {{x: [0, 0, 1]}}\n",
        encoding="utf-8",
    )
    return files


def _run(args: Sequence[str]) -> tuple[int, str, str]:
    result = CliRunner().invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result.exit_code, result.stdout, result.stderr


def _clean(text: str, *, github: bool) -> None:
    """No raw non-printable character in any line, no line a workflow command but
    gcasing's own annotations (whose fields are percent-encoded: no ``:`` in them)."""
    for line in text.split("\n"):
        assert line.isprintable(), repr(line)
        if github and line.startswith("::"):
            assert GITHUB.fullmatch(line) and not ANYWHERE.search(line), line
        else:
            assert not _command(line), line


def _names(value: Any) -> set[str]:
    """Every string of a JSON document (keys and values)."""
    if isinstance(value, dict):
        return {str(k) for k in value} | set().union(*map(_names, value.values()))
    if isinstance(value, list):
        return set().union(*map(_names, value))
    return {value} if isinstance(value, str) else set()


POSE = "0.02,-0.01,0"  # a constraint singularity of the 3-UPU: leg reasons in the output
UPU_RANGES = ["--range", "x=-0.05:0.05:3", "--range", "y=0:0:1", "--range", "z=0:0.35:2"]


def _commands(files: dict[str, Path]) -> list[tuple[list[Any], str, tuple[int, ...]]]:
    """(arguments, format, exit codes allowed) of every command and format."""
    robot, urdf_like, mjcf = files["robot"], files["mechanism"], files["mjcf"]
    motor = str(files["motor"])
    sub = ["--base", "left-hip-pitch", "--platform", "left-tarsus", "--actuated", "left-knee"]
    runs: list[tuple[list[Any], str, tuple[int, ...]]] = []
    for fmt in ("table", "json", "github"):
        runs.append((["check", robot, "--pose", POSE], fmt, (1,)))
        runs.append((["check", urdf_like], fmt, (0, 1)))
        runs.append((["check", mjcf, *sub], fmt, (0, 1)))
    for fmt in ("table", "json"):
        runs.append((["explain", robot, "--pose", POSE], fmt, (1,)))
        runs.append((["explain", urdf_like], fmt, (0, 1)))
    for fmt in ("table", "json", "csv", "github"):
        runs.append((["scan", robot, *UPU_RANGES], fmt, (1,)))
        runs.append((["scan", robot, "--poses", files["poses"]], fmt, (1,)))
        runs.append((["scan", urdf_like, "--range", f"{motor}=-0.2:0.2:3"], fmt, (0, 1)))
        runs.append((["gate", files["design"]], fmt, (1,)))
        runs.append((["gate", files["loop_design"]], fmt, (0, 1)))
    for fmt in ("table", "json", "csv"):
        runs.append((["sweep", files["sweep"], "--workers", "1"], fmt, (0, 1)))
    return runs


def test_every_command_and_format_keeps_file_text_inert(corpus: dict[str, Path]) -> None:
    for args, fmt, codes in _commands(corpus):
        code, out, err = _run([*args, "--format", fmt])
        where = f"{args[0]} {Path(args[1]).name!r} --format {fmt}"
        assert code in codes, (where, code, err)
        _clean(out, github=fmt == "github")
        _clean(err, github=False)
        hostile = (HOSTILE, HOSTILE_XML, HOSTILE_FILE)
        if fmt == "json":  # the true text, in a name or a path
            strings = _names(json.loads(out))
            assert any(h in s for h in hostile for s in strings), where
        elif fmt == "table":  # the text as shown() spells it
            assert any(shown(h) in out for h in hostile), (where, out)
        elif fmt == "github":
            assert "\\n%3A%3Aerror%3A%3Aforged" in out, (where, out)  # escaped, then encoded


def test_json_gives_every_name_back(corpus: dict[str, Path]) -> None:
    _, out, _ = _run(["check", corpus["robot"], "--pose", POSE, "--format", "json"])
    document = json.loads(out)
    assert document["robot"] == HOSTILE
    assert document["file"] == str(corpus["robot"])
    assert "leg1" + HOSTILE in _names(document)
    _, out, _ = _run(["check", corpus["mechanism"], "--format", "json"])
    document = json.loads(out)
    assert HOSTILE in _names(document)  # the notes
    assert str(corpus["motor"]) in _names(document)  # the joint's name
    assert HOSTILE_XML in _names(document)  # <robot name>
    assert "\\u202e" in out and "\u202e" not in out  # ASCII JSON: bidi never raw
    assert "\\u0023#[error]az" in out and "##[" not in out


def test_table_shows_markup_and_emoji_codes_as_text(corpus: dict[str, Path]) -> None:
    _, out, _ = _run(["check", corpus["robot"], "--pose", POSE])
    assert "[bold]b[/bold] [link=http://x]l[/link] :warning:" in out
    assert "\\n::error::forged\\n  ::stop-commands::tok\\r\\x23#[error]az \\x23#vso[x]v" in out
    assert "⚠" not in out


def test_error_lines_escape_what_they_quote(corpus: dict[str, Path]) -> None:
    missing = corpus["robot"].parent / "missing\n::error::gone\x1b[31m.yaml"
    cases: list[list[Any]] = [
        ["check", corpus["bad_key"]],
        ["check", corpus["bad_value"]],
        ["check", corpus["nul"]],
        ["check", missing],
        ["gate", corpus["nul_path"]],
        ["check", corpus["robot"], "--pose", "0,0\n::error::pose\x1b[31m,0.35"],
        ["scan", corpus["robot"], "--range", "x\n::error::range=0:1:2"],
        ["gate", corpus["robot"].parent / "nothing\n::error::design.yaml"],
    ]
    for args in cases:
        code, out, err = _run(args)
        assert code == 2, (args, out, err)
        assert len(err.splitlines()) == 1 and err.startswith("gcasing: "), (args, err)
        _clean(err, github=False)
        _clean(out, github=False)


def test_plot_titles_and_labels_escape_names(
    corpus: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import matplotlib.figure

    from gcasing.io import plots

    seen: list[str] = []
    real = plots.plot_map

    def capture(
        path: Any, mechanism: str, grid: Any, data: Any, units: Any, format: str | None = None
    ) -> None:
        fig = plots.singularity_map(mechanism, grid, data, units)
        assert isinstance(fig, matplotlib.figure.Figure)
        for ax in fig.axes:
            seen.extend([ax.get_title(), ax.get_xlabel(), ax.get_ylabel()])
        real(path, mechanism, grid, data, units, format)  # draws: no mathtext from a name

    monkeypatch.setattr(plots, "plot_map", capture)
    plot = tmp_path / "map.png"
    code, _, err = _run(
        [
            *("scan", corpus["mechanism"], "--plot", plot),
            *("--range", f"{corpus['motor']}=-0.2:0.2:3", "--range", "mot2=-0.2:0.2:3"),
        ]
    )
    assert code in (0, 1), err
    assert plot.stat().st_size > 0
    assert seen
    for text in seen:
        for line in text.split("\n"):
            assert line.isprintable(), repr(line)
    assert any(shown(HOSTILE_XML).replace("$", "\\$") in t for t in seen)  # the title


def test_design_map_title_and_labels_escape_names(tmp_path: Path) -> None:
    import numpy as np

    from gcasing.io import plots

    points = np.array([[0.2, 0.1], [0.3, 0.1], [0.2, 0.2], [0.3, 0.2]])
    args = ((HOSTILE, "b" + HOSTILE), points, np.array([0.1, 0.2, np.nan, 0.3]))
    kwargs: dict[str, Any] = {"measure": "sigma_ratio", "margin": 0.15, "title": HOSTILE}
    fig = plots.design_map(*args, np.array([True, True, False, False]), **kwargs)
    (ax, *_) = fig.axes
    for text in (ax.get_title(), ax.get_xlabel(), ax.get_ylabel()):
        assert text.isprintable() and "\\x1b[31m" in text, repr(text)
    assert ax.get_title() == shown(HOSTILE).replace("$", "\\$")
    plots.plot_design_map(str(tmp_path / "designs.png"), *args, np.ones(4, bool), **kwargs)
    assert (tmp_path / "designs.png").stat().st_size > 0  # a "$" is not mathtext

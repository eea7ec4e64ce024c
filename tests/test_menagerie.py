"""Acceptance of issue #22 on the Menagerie files in the repository: for every model of
tests/data/menagerie that the corpus finder selects (benchmarks/menagerie_corpus.py: an
``<equality>`` or a tendon actuator, found by parsing), gcasing's mobility plus its idle
motions equals MuJoCo's nullity of the equality-constraint Jacobian at the file's
configuration (tests/mujoco_oracle.py), and gcasing counts the actuators MuJoCo counts
(``nu``). The same comparison over the whole Menagerie is the benchmark script's table.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "menagerie"


def _corpus() -> ModuleType:
    if "menagerie_corpus" in sys.modules:
        return sys.modules["menagerie_corpus"]
    spec = importlib.util.spec_from_file_location(
        "menagerie_corpus", ROOT / "benchmarks" / "menagerie_corpus.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["menagerie_corpus"] = module
    spec.loader.exec_module(module)
    return module


C = _corpus()
EVERY, SELECTED = C.find_models(DATA)


def test_every_file_is_considered() -> None:
    """The finder looks at every model file of tests/data/menagerie (and these files all
    have a loop or a coupling: all are selected)."""
    assert sorted(EVERY) == sorted(DATA.glob("*/*.xml"))
    assert [c.path for c in SELECTED] == sorted(EVERY)


@pytest.mark.parametrize("candidate", SELECTED, ids=lambda c: f"{c.model}/{c.path.name}")
def test_mobility_and_actuators_match_mujoco(candidate: object) -> None:
    path = candidate.path  # type: ignore[attr-defined]
    oracle = C.oracle_row(path)
    assert "nullity" in oracle, oracle
    ours = C.gcasing_row(path)
    assert "mobility" in ours, ours
    assert ours["mobility"] + ours["idle"] == oracle["nullity"], (ours, oracle)
    assert ours["actuators"] == oracle["nu"], (ours, oracle)


MODEL = """<mujoco>{include}
  <worldbody><body name="b"><joint name="j"/><geom size="0.1"/>
    <body name="c"><joint name="k"/><geom size="0.1"/></body></body></worldbody>
  {extra}
</mujoco>"""


def _folder(root: Path, name: str, files: dict[str, str]) -> None:
    folder = root / name
    folder.mkdir()
    for file, text in files.items():
        (folder / file).write_text(text)


def test_finder(tmp_path: Path) -> None:
    """Selected: an equality (also one in an included file), a tendon actuator; not
    selected: a joint actuator alone; a scene and an included fragment are not models."""
    eq = '<equality><joint joint1="j" joint2="k"/></equality>'
    tendon = (
        '<tendon><fixed name="t"><joint joint="j" coef="1"/></fixed></tendon>'
        '<actuator><motor tendon="t"/></actuator>'
    )
    _folder(tmp_path, "a_eq", {"a.xml": MODEL.format(include="", extra=eq)})
    _folder(
        tmp_path,
        "b_include",
        {
            "b.xml": MODEL.format(include='<include file="eq.xml"/>', extra=""),
            "eq.xml": f"<mujoco>{eq}</mujoco>",
            "scene.xml": '<mujoco><include file="b.xml"/><worldbody/></mujoco>',
        },
    )
    _folder(tmp_path, "c_tendon", {"c.xml": MODEL.format(include="", extra=tendon)})
    _folder(
        tmp_path,
        "d_plain",
        {"d.xml": MODEL.format(include="", extra='<actuator><motor joint="j"/></actuator>')},
    )
    every, selected = C.find_models(tmp_path)
    assert [p.name for p in every] == ["a.xml", "b.xml", "c.xml", "d.xml"]
    assert [(c.model, c.reasons) for c in selected] == [
        ("a_eq", ("equality:joint",)),
        ("b_include", ("equality:joint",)),
        ("c_tendon", ("tendon-actuator:t",)),
    ]

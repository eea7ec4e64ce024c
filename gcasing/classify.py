"""The classes of Sec. IV and their geometric singularity conditions.

Given a pose's governing lines (:func:`gcasing.wrenches.evaluate`), find which
class of the paper they belong to — possibly through an *equivalent* basis of
the legs' wrench systems — choose the twelve Grassmann–Cayley points as the
paper does, evaluate the superbracket, and evaluate the class's conditions:

- class I, three forces and three couples: Eqs. (14)–(15);
- class II, two pairs of intersecting forces and two couples: Eqs. (16)–(18);
- class III, six forces with at least two pairs parallel: Eqs. (19)–(27).

The conditions' values, on stacks of poses, and the words of the figures' cases are
:mod:`gcasing.verdict.conditions`'; here each class's twelve points and rows are chosen
and its representation built.

All geometry is made dimensionless first: points are taken relative to the
platform reference point and divided by the robot's length scale; directions
and couple axes are unit vectors. Every condition is an exact factorisation of
the determinant of the rows it is computed from (see ``docs/conventions.md``):

- class I: ``det [F1 F2 F3 M1 M2 M3] = actuation · constraint``;
- class II: ``det [F11 F12 F21 F22 M1 M2] = (m1 × m2) · m3``;
- class III: ``det [ab cd ef gh ij kl] = −Eq. (26)`` (lines of unit direction,
  each parallel pair oriented alike), and the superbracket equals Eq. (26).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray, cross
from gcasing.model.robot import Robot
from gcasing.screws import line_from_points
from gcasing.verdict.conditions import (
    _case_one,
    _case_three,
    _parallel,
    _unit,
    class_one_conditions,
    class_three_conditions,
    class_two_conditions,
    meeting_pairs,
)
from gcasing.verdict.gca import (
    SUPERBRACKET_MONOMIALS,
    superbracket,
    superbracket_terms,
)
from gcasing.verdict.results import Structure, Verdict, Wrench

__all__ = [
    "DEFAULT_CASE_TOL",
    "Classification",
    "Condition",
    "Representation",
    "classify",
]

DEFAULT_CASE_TOL = 1e-7
"""A unit condition (a sine, a volume of unit vectors) whose magnitude is at most
this counts as vanishing when the geometric case is named."""


@dataclass(frozen=True)
class Condition:
    """One named singularity condition.

    ``value`` is computed on the representation's own lines (unit directions,
    dimensionless points); ``unit`` on unit vectors, in [−1, 1].
    """

    name: str
    equation: str
    value: float
    unit: float
    formula: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "equation": self.equation,
            "value": self.value,
            "unit": self.unit,
            "formula": self.formula,
        }


@dataclass(frozen=True)
class Representation:
    """The rows of one basis of the legs' wrench systems, in the paper's order.

    Attributes
    ----------
    name
        ``"governing lines"`` (constraint + actuation wrenches) or
        ``"chain forces"`` (each branch chain's actuation force, Eqs. (29), (33)).
    klass
        ``"I"``, ``"II"``, ``"III"`` or ``"general"``.
    rows
        The wrenches in the paper's order for the class.
    matrix
        Shape (6, 6): the rows as dimensionless Plücker vectors (the lines of the points).
    points
        Shape (12, 4): the GCA points a … l (dimensionless), or empty for ``general``.
    superbracket
        Eq. (13) on those points.
    vanishing
        Indices (1-based, ``y1 … y24``) of the monomials that vanish, with a reason each.
    conditions
        The class's conditions by name.
    case
        The geometric case that holds, in words, with the paper's figure.
    labels
        The paper's names of the twelve points in the positions a … l of Eq. (13):
        ``"abcdefghgihi"`` for class I (lines ab, cd, ef, gh, gi, hi), ``"abcbdefeghih"``
        for class II (ab, cb, de, fe, gh, ih), ``"abcdefghijkl"`` for class III.
    """

    name: str
    klass: str
    rows: tuple[Wrench, ...]
    matrix: FloatArray
    points: FloatArray
    superbracket: float | None
    conditions: dict[str, Condition] = field(default_factory=dict)
    case: str = ""
    labels: str = ""

    @functools.cached_property
    def vanishing(self) -> tuple[tuple[int, str], ...]:
        """Indices (1-based, ``y1 … y24``) of the monomials that vanish, with a reason
        each: words for ``explain`` and JSON, computed when first asked for (a scan's
        rows never are)."""
        return _vanishing(self.points, 1e-12) if len(self.points) else ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "representation": self.name,
            "class": self.klass,
            "superbracket": self.superbracket,
            "points": self.points.tolist(),
            "point_labels": self.labels,
            "vanishing_monomials": [{"y": k, "why": why} for k, why in self.vanishing],
            "conditions": {name: c.to_dict() for name, c in self.conditions.items()},
            "case": self.case,
        }


@dataclass(frozen=True)
class Classification:
    """The class of a pose's governing lines and its conditions.

    ``klass`` is the class of the first representation that belongs to one (the
    governing lines first); ``equivalent_classes`` are the classes of the other
    representations, which must give the same verdict (Sec. V.B). At a continuum of
    assemblies there are no representations (their lines are one member's of the
    family) and ``continuum`` says so: it is the case.
    """

    klass: str
    equivalent_classes: tuple[str, ...]
    representations: tuple[Representation, ...]
    continuum: str = ""

    @property
    def primary(self) -> Representation | None:
        for rep in self.representations:
            if rep.klass == self.klass:
                return rep
        return None

    def conditions(self) -> dict[str, Condition]:
        rep = self.primary
        return {} if rep is None else dict(rep.conditions)

    def case(self) -> str:
        rep = self.primary
        return self.continuum if rep is None else rep.case

    def to_dict(self) -> dict[str, Any]:
        return {
            "class": self.klass,
            "equivalent_classes": list(self.equivalent_classes),
            "representations": [r.to_dict() for r in self.representations],
        }


# --- helpers --------------------------------------------------------------------------


def _finite(x: FloatArray) -> FloatArray:
    return np.asarray(np.r_[x, 1.0], dtype=float)


def _infinite(x: FloatArray) -> FloatArray:
    return np.asarray(np.r_[x, 0.0], dtype=float)


def _point(w: Wrench) -> FloatArray:
    assert w.point is not None  # forces always carry a point
    return w.point


def _vanishing(points: FloatArray, tol: float) -> tuple[tuple[int, str], ...]:
    terms = superbracket_terms(points)
    largest = max(float(np.max(np.abs(terms))), 1e-300)
    out = []
    for k, (_, *words) in enumerate(SUPERBRACKET_MONOMIALS):
        if abs(terms[k]) > tol * max(largest, 1.0):
            continue
        why = "its brackets vanish for this geometry"
        for word in words:
            idx = ["abcdefghijkl".index(ch) for ch in word]
            rows = points[idx]
            repeated = len({tuple(np.round(r, 12)) for r in rows}) < 4
            if repeated:
                why = f"[{word}] repeats a point"
                break
            if np.all(rows[:, 3] == 0):
                why = f"[{word}] has four points at infinity (all in the plane at infinity)"
                break
            if abs(np.linalg.det(rows.T)) <= tol:
                why = f"[{word}] has four coplanar points"
                break
        out.append((k + 1, why))
    return tuple(out)


# --- class I ----------------------------------------------------------------------------


def _class_one(
    name: str, forces: list[Wrench], couples: list[Wrench], tol: float
) -> Representation:
    s = [f.direction for f in forces]
    r = [_point(f) for f in forces]
    n = [c.direction for c in couples]
    # Sec. IV.B: a, c, e on the forces; b, d, f their points at infinity; g, h, i at infinity
    # with gh, gi, hi the three couples.
    g, h, i = cross(n[0], n[1]), cross(n[0], n[2]), cross(n[1], n[2])
    a, b, c, d, e, f = (
        _finite(r[0]),
        _infinite(s[0]),
        _finite(r[1]),
        _infinite(s[1]),
        _finite(r[2]),
        _infinite(s[2]),
    )
    points = np.array(
        [
            a,
            b,
            c,
            d,
            e,
            f,
            _infinite(g),
            _infinite(h),
            _infinite(g),
            _infinite(i),
            _infinite(h),
            _infinite(i),
        ]
    )
    matrix = np.array(
        [np.r_[si, cross(ri, si)] for si, ri in zip(s, r, strict=True)]
        + [np.r_[np.zeros(3), ni] for ni in n]
    )
    # Eq. (14): the superbracket of these points is [abdf][cghi][eghi] (tests check it).
    values = class_one_conditions([x[None] for x in s], [x[None] for x in n])
    actuation, constraint = float(values["actuation"][0]), float(values["constraint"][0])
    # det [F1 F2 F3 M1 M2 M3] = actuation · constraint; for the Delta-linear seen as class I
    # this product is Eq. (31), s11 · (s21 × s31) times (n2 × n3) · n1, up to sign.
    conditions = {
        "actuation": Condition("actuation", "(15a)", actuation, actuation, "(s1 x s2) . s3"),
        "constraint": Condition("constraint", "(15b)", constraint, constraint, "(n1 x n2) . n3"),
    }
    case = _case_one(s, n, actuation, constraint, tol)
    return _named(
        name, "I", tuple(forces + couples), matrix, points, conditions, case, "abcdefghgihi"
    )


def _named(
    name: str,
    klass: str,
    rows: tuple[Wrench, ...],
    matrix: FloatArray,
    points: FloatArray,
    conditions: dict[str, Condition],
    case: str,
    labels: str,
) -> Representation:
    """A representation of a named class, its superbracket and vanishing monomials
    derived from its twelve points."""
    return Representation(
        name,
        klass,
        rows,
        matrix,
        points,
        superbracket(points),
        conditions,
        case,
        labels=labels,
    )


# --- class II ---------------------------------------------------------------------------


def _meeting_pair(
    f1: Wrench, f2: Wrench, couples: list[Wrench], tol: float
) -> tuple[Wrench, Wrench, FloatArray] | None:
    """Two forces made to intersect, moving ``f1`` by the representation's couples
    (:func:`meeting_pairs` on a stack of one); None where they cannot be."""
    normals = np.array([c.direction for c in couples]).reshape(1, -1, 3)
    moment, anchor, point, found, _ = meeting_pairs(
        (f1.direction[None], f1.screw[None, 3:], _point(f1)[None]),
        (f2.direction[None], f2.screw[None, 3:], _point(f2)[None]),
        normals,
        tol,
    )
    if not found[0]:
        return None
    if np.array_equal(moment[0], f1.screw[3:]):
        return f1, f2, point[0]
    screw = np.r_[f1.screw[:3], moment[0]]
    shifted = Wrench(
        f1.leg, f1.role, screw, "force", f1.direction, anchor[0], 0.0, f1.joint, f1.branch
    )
    return shifted, f2, point[0]


def _class_two(
    name: str,
    pairs: list[tuple[Wrench, Wrench, FloatArray]],
    couples: list[Wrench],
    tol: float,
) -> Representation:
    (f11, f12, x1), (f21, f22, x2) = pairs
    b, e = x1, x2
    s11, s12, s21, s22 = f11.direction, f12.direction, f21.direction, f22.direction
    n1, n2 = couples[0].direction, couples[1].direction
    # Sec. IV.C: lines ab, cb, de, fe; couples gh, ih with h = n1 x n2 at infinity.
    hvec = cross(n1, n2)
    gvec, ivec = cross(n1, hvec), cross(n2, hvec)
    a, c, d, f = b + s11, b + s12, e + s21, e + s22
    points = np.array(
        [
            _finite(a),
            _finite(b),
            _finite(c),
            _finite(b),
            _finite(d),
            _finite(e),
            _finite(f),
            _finite(e),
            _infinite(gvec),
            _infinite(hvec),
            _infinite(ivec),
            _infinite(hvec),
        ]
    )
    matrix = np.array(
        [np.r_[sv, cross(p, sv)] for sv, p in ((s11, b), (s12, b), (s21, e), (s22, e))]
        + [np.r_[np.zeros(3), n1], np.r_[np.zeros(3), n2]]
    )
    # Eq. (16) is the superbracket of these points; Eq. (17) writes it as the meet of the
    # planes (abc), (dfe), (beh) and the plane at infinity (gih), with normals m1, m2, m3.
    values = {
        key: value[0]
        for key, value in class_two_conditions(
            b[None], e[None], [s11[None], s12[None], s21[None], s22[None]], [n1[None], n2[None]]
        ).items()
    }
    m1, m2, m3 = values["m1"], values["m2"], values["m3"]
    planes, unit = float(values["planes"]), float(values["planes_unit"])
    degenerate = float(values["degenerate_plane"])
    conditions = {
        "planes": Condition(
            "planes", "(18)", planes, unit, "(m1 x m2) . m3, m3 = (e - b) x (n1 x n2)"
        ),
        "degenerate_plane": Condition(
            "degenerate_plane",
            "(17)",
            degenerate,
            float(values["degenerate_plane_unit"]),
            "|n1 x n2| |m1| |m2| |m3|",
        ),
    }
    if degenerate <= tol:
        which = [k for k, m in (("abc", m1), ("dfe", m2), ("beh", m3)) if np.linalg.norm(m) <= tol]
        what = f"plane ({which[0]})" if which else "the plane at infinity's meet"
        case = f"Fig. 2 (i): {what} degenerates into a line"
    elif abs(unit) <= tol:
        case = (
            "Fig. 2 (ii): the four planes (abc), (dfe), (beh) and the plane at infinity "
            "meet in a point"
        )
        if _parallel(m1, m2, tol):
            case += "; m1 and m2 are parallel (Fig. 7)"
    else:
        case = "regular: the four planes of Eq. (17) have no common point"
    rows = (f11, f12, f21, f22, couples[0], couples[1])
    return _named(name, "II", rows, matrix, points, conditions, case, "abcbdefeghih")


# --- class III --------------------------------------------------------------------------


def _class_three(name: str, lines: list[Wrench], tol: float) -> Representation:
    # lines: ab, cd, ef, gh, ij, kl with ef || gh and ij || kl.
    anchors = [_point(w) for w in lines]
    dirs = [w.direction.copy() for w in lines]
    for first, second in ((2, 3), (4, 5)):
        if dirs[first] @ dirs[second] < 0:
            dirs[second] = -dirs[second]  # orient each parallel pair alike
    pts = []
    for p, sv in zip(anchors, dirs, strict=True):
        pts += [p, p + sv]
    points = np.array([_finite(x) for x in pts])
    matrix = np.array([line_from_points(points[2 * m], points[2 * m + 1]) for m in range(6)])
    # Eqs. (8), (12), (24)-(27) on a stack of one (class_three_conditions).
    v = {
        key: float(x[0])
        for key, x in class_three_conditions(
            [x[None] for x in anchors], [x[None] for x in dirs]
        ).items()
    }
    conditions = {
        "eq27": Condition(
            "eq27",
            "(27)",
            v["eq27"],
            v["eq27_unit"],
            "[cd.N][tu.(ub x ab)] - [ab.N][tu.(ud x cd)]",
        ),
        "N": Condition("N", "(26)", v["N"], v["N"], "|N|, N = ef x ij"),
        "tu": Condition(
            "tu",
            "(24)",
            v["tu"],
            v["tu_unit"],
            "|tu|: line common to the planes of legs II and III",
        ),
        "tuba": Condition("tuba", "(24a)", v["tuba"], v["tuba_unit"], "[tuba] = (ijk ^ feg) ^ ba"),
        "tudc": Condition("tudc", "(24b)", v["tudc"], v["tudc_unit"], "[tudc] = (ijk ^ feg) ^ dc"),
    }
    case = _case_three(dirs, v["eq27_unit"], v["tu_unit"], v["N"], v["tuba"], v["tudc"], tol)
    return _named(name, "III", tuple(lines), matrix, points, conditions, case, "abcdefghijkl")


# --- arrangement ------------------------------------------------------------------------


def _arrange(name: str, rows: Sequence[Wrench], tol: float) -> Representation:
    # The classes are defined by actuation forces and constraint moments (Sec. IV.A):
    # a constraint force or an actuation couple puts the lines outside them.
    forces = [w for w in rows if w.type == "force" and w.role == "actuation"]
    couples = [w for w in rows if w.type == "couple" and w.role == "constraint"]
    if len(rows) == 6 and len(forces) == 3 and len(couples) == 3:
        return _class_one(name, forces, couples, tol)
    if len(rows) == 6 and len(forces) == 4 and len(couples) == 2:
        for order in ((0, 1, 2, 3), (0, 2, 1, 3), (0, 3, 1, 2)):
            first = _meeting_pair(forces[order[0]], forces[order[1]], couples, tol)
            second = _meeting_pair(forces[order[2]], forces[order[3]], couples, tol)
            if first is not None and second is not None:
                return _class_two(name, [first, second], couples, tol)
    if len(rows) == 6 and len(forces) == 6:
        parallel_pairs = [
            (i, j)
            for i, j in itertools.combinations(range(6), 2)
            if _parallel(forces[i].direction, forces[j].direction, tol)
        ]
        for (p1, p2), (p3, p4) in itertools.combinations(parallel_pairs, 2):
            rest = [k for k in range(6) if k not in (p1, p2, p3, p4)]
            if len(rest) == 2:
                arranged = [rest[0], rest[1], p1, p2, p3, p4]
                return _class_three(name, [forces[k] for k in arranged], tol)
    matrix = np.array([w.screw for w in rows]).reshape(-1, 6)
    return Representation(name, "general", tuple(rows), matrix, np.zeros((0, 4)), None)


def _dimensionless_wrench(w: Wrench, origin: FloatArray, scale: float) -> Wrench:
    screw = w.screw.copy()
    screw[3:] = (screw[3:] - cross(origin, screw[:3])) / scale
    if w.type == "couple":
        screw[3:] = w.direction
    point = None if w.point is None else (w.point - origin) / scale
    return dataclasses.replace(w, screw=screw, point=point)


def _dimensionless(verdict: Verdict, scale: float) -> Verdict:
    o = verdict.origin

    def move(ws: Sequence[Wrench]) -> tuple[Wrench, ...]:
        return tuple(_dimensionless_wrench(w, o, scale) for w in ws)

    legs = tuple(
        dataclasses.replace(
            lw,
            constraint=move(lw.constraint),
            actuation=move(lw.actuation),
            chain_actuation=move(lw.chain_actuation),
        )
        for lw in verdict.legs
    )
    return dataclasses.replace(verdict, rows=move(verdict.rows), legs=legs, origin=np.zeros(3))


def classify(
    robot: Robot,
    verdict: Verdict,
    *,
    tol: float = DEFAULT_CASE_TOL,
    structure: Structure | None = None,
) -> Classification:
    """Assign the class of Sec. IV and evaluate its conditions at an evaluated pose.

    With the robot's ``structure`` (:class:`gcasing.verdict.results.Structure`), the class
    read at a regular pose is kept where the rows still have its shape, so a
    singular pose shows which of that class's conditions vanishes.
    """
    if verdict.status != "assembled" or not verdict.rows:
        return Classification("general", (), ())
    # Work in dimensionless coordinates (centred on the platform point, lengths over the
    # length scale), so every tolerance below is unit- and placement-independent.
    verdict = _dimensionless(verdict, robot.length_scale)
    # Each leg's own wrenches, unreduced, when they are six: at a constraint singularity
    # the three couples of a class-I robot are dependent but still its governing lines.
    per_leg = [w for lw in verdict.legs for w in (*lw.constraint, *lw.actuation)]
    rows = per_leg if len(per_leg) == 6 else list(verdict.rows)
    representations = [_arrange("governing lines", rows, tol)]
    if any(lw.chain_forces_span for lw in verdict.legs):
        alternative: list[Wrench] = []
        for lw in verdict.legs:
            if lw.chain_forces_span:
                alternative += list(lw.chain_actuation)
            else:
                alternative += [w for w in rows if w.leg == lw.leg]
        if len(alternative) == 6:
            representations.append(_arrange("chain forces", alternative, tol))
    named = [r.klass for r in representations if r.klass != "general"]
    if (
        structure is not None
        and structure.klass not in ("", "general")
        and (structure.klass not in named)
    ):
        # The rows have lost the class's shape to the tolerances (a couple tilted into a
        # screw of tiny pitch by the pose's rounding): read them as the class's kinds.
        kept = _arrange("governing lines", [_as_class_kind(w) for w in rows], tol)
        if kept.klass == structure.klass:
            representations = [kept, *representations[1:]]
            named = [kept.klass, *named]
    klass = named[0] if named else "general"
    equivalent = tuple(c for c in named[1:] if c != klass) if named else ()
    if verdict.free_motions:
        # A continuum of assemblies: the lines, and so every condition, are one member's
        # of the family (results.with_free_motions); the class is the structure's.
        words = "; ".join(m.words for m in verdict.free_motions)
        return Classification(klass, equivalent, (), f"a continuum of assemblies: {words}")
    return Classification(klass, equivalent, tuple(representations))


def _as_class_kind(w: Wrench) -> Wrench:
    """A (dimensionless) row read as the classes read it: a constraint row as a couple
    about its moment part, an actuation row as the force along its axis."""
    if w.role == "constraint" and w.type != "couple":
        n = _unit(w.screw[3:])
        return dataclasses.replace(
            w, type="couple", screw=np.r_[np.zeros(3), n], direction=n, point=None
        )
    if w.role == "actuation" and w.type == "screw" and w.point is not None:
        s = _unit(w.screw[:3])
        return dataclasses.replace(
            w, type="force", screw=np.r_[s, cross(w.point, s)], direction=s, pitch=0.0
        )
    return w

"""One call from a pose to the full answer: assembly, verdict, class, conditions, margin.

This is the layer the command line uses; it never prints. A pose that cannot be
assembled, or that is malformed, gives a :class:`PoseResult` with that status
instead of raising, so a batch never stops on one bad pose.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.classify import Classification, classify
from gcasing.errors import GcasingError
from gcasing.kinematics.assembled import Assembly, PoseError
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.robot import POSE_COORDINATES, Robot, pose_twists
from gcasing.verdict.continua import free_motions
from gcasing.verdict.motion import check_motion
from gcasing.verdict.results import Structure, Verdict, with_free_motions
from gcasing.verdict.screw_systems import reciprocal_products
from gcasing.wrenches import DEFAULT_SINGULAR_TOL, evaluate

__all__ = [
    "NUMERIC_FAILURES",
    "POSE_FAILURES",
    "Analyzer",
    "PoseResult",
    "aspect_sign",
    "aspect_signs",
    "invalid_result",
    "margin_measure",
    "modes_text",
    "passes_margin",
]

NUMERIC_FAILURES: tuple[type[Exception], ...] = (
    np.linalg.LinAlgError,
    FloatingPointError,
    OverflowError,
    ZeroDivisionError,
)
"""Failures of the numerics at one pose (an SVD that does not converge, an overflow):
that pose's row is ``invalid`` with the reason, and a batch goes on."""


POSE_FAILURES: tuple[type[Exception], ...] = (PoseError, *NUMERIC_FAILURES)
"""What makes one pose's result ``invalid`` instead of stopping a batch."""


@dataclass(frozen=True)
class PoseResult:
    """Everything gcasing says about one pose.

    Attributes
    ----------
    task
        The requested task coordinates (name → value); for an actuator request,
        the task coordinates of the pose found.
    status
        ``"assembled"``, ``"unreachable"`` or ``"invalid"`` (a malformed request).
    message
        Why a pose is unreachable or invalid; for an assembled pose, the working-mode
        note of its assembly (:attr:`gcasing.kinematics.assembled.Assembly.working_mode`).
    modes
        Leg name → the working mode the result is in (assembled), or was asked in (not
        assembled); ``None`` for a leg without named modes (docs/robot-format.md,
        "Working and assembly modes").
    asked_modes
        Leg → the working mode the pose was asked in (the declared ones).
    assembly_mode
        ``"reference"`` when the pose is in the reference pose's aspect of its working
        modes (the sign of det ∂q_a/∂task, :func:`aspect_sign`, is the reference's),
        ``"other"`` when it is in the other one (reached from the reference only across
        an actuation singularity), ``None`` where the sign is not defined (a
        singularity, or as many actuators as task coordinates not given).
    """

    task: dict[str, float]
    status: str
    assembly: Assembly | None = None
    verdict: Verdict | None = None
    classification: Classification | None = None
    message: str = ""
    actuators: dict[str, float] = field(default_factory=dict)
    modes: dict[str, str | None] = field(default_factory=dict)
    asked_modes: dict[str, str | None] = field(default_factory=dict)
    assembly_mode: str | None = None

    @property
    def kind(self) -> str:
        if self.status == "invalid":
            return "invalid"
        return self.verdict.kind if self.verdict is not None else "unreachable"

    @property
    def klass(self) -> str | None:
        return self.classification.klass if self.classification is not None else None

    @property
    def det(self) -> float | None:
        """The normalised determinant (``None`` without exactly six rows or unassembled)."""
        return self.verdict.det if self.verdict is not None else None

    @property
    def sigma_ratio(self) -> float | None:
        """σ_min/σ_max of the normalised matrix (``None`` when not assembled)."""
        if self.verdict is None or self.verdict.status != "assembled":
            return None
        return self.verdict.sigma_ratio

    @property
    def case(self) -> str:
        """The geometric case, in words."""
        return self.classification.case() if self.classification is not None else ""

    @property
    def reason(self) -> str:
        """Why the verdict holds (and any working-mode note), or why the pose failed."""
        if self.verdict is None or self.verdict.status != "assembled":
            return self.message or (self.verdict.reason if self.verdict is not None else "")
        return "; ".join(text for text in (self.verdict.reason, self.message) if text)

    def conditions(self) -> dict[str, tuple[float, float]]:
        """Condition name → (raw value, unit value) of the primary class."""
        if self.classification is None:
            return {}
        return {n: (c.value, c.unit) for n, c in self.classification.conditions().items()}

    def measure(self, name: str) -> float:
        """The margin measure ``name`` at this pose (``nan`` when it does not apply).

        ``sigma_ratio`` (σ_min/σ_max), ``det`` (|normalised det|), ``condition`` (the
        smallest |unit condition| of the class), or a condition's own name.
        """
        return margin_measure(self, name)

    def passes(self, measure: str, margin: float) -> bool:
        """True when assembled, regular, and ``measure`` is at least ``margin``."""
        return passes_margin(self, measure, margin)

    def to_dict(self) -> dict[str, Any]:
        """The JSON record of ``docs/cli.md``."""
        out: dict[str, Any] = {
            "task": self.task,
            "status": self.status,
            "kind": self.kind,
            "class": self.klass,
            "equivalent_classes": list(self.classification.equivalent_classes)
            if self.classification
            else [],
            "det": None,
            "sigma_ratio": None,
            "conditions": {},
            "conditions_unit": {},
            "case": "",
            "lines": [],
            "uncontrolled": [],
            "message": self.message,
            "modes": dict(self.modes),
            "assembly": self.assembly_mode,
        }
        if self.actuators:
            out["actuators"] = self.actuators
        if self.assembly is not None:
            out["pose"] = dict(
                zip(("x", "y", "z", "rx", "ry", "rz"), self.assembly.pose.tolist(), strict=True)
            )
            out["residual"] = self.assembly.residual
        if self.verdict is not None and self.verdict.status == "assembled":
            v = self.verdict.to_dict()
            out.update(
                det=v["det"],
                sigma_ratio=v["sigma_ratio"],
                accuracy=v["accuracy"],
                within_accuracy=v["within_accuracy"],
                rank=v["rank"],
                lines=v["lines"],
                uncontrolled=v["uncontrolled"],
                reason=v["reason"],
            )
            if v["free_motions"]:  # a continuum of assemblies (det and sigma_ratio null)
                out["free_motions"] = v["free_motions"]
        if self.classification is not None:
            conditions = self.conditions()
            out["conditions"] = {n: raw for n, (raw, _) in conditions.items()}
            out["conditions_unit"] = {n: unit for n, (_, unit) in conditions.items()}
            out["case"] = self.classification.case()
        return out


class _Row(Protocol):
    @property
    def status(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def det(self) -> float | None: ...
    @property
    def sigma_ratio(self) -> float | None: ...
    def conditions(self) -> dict[str, tuple[float, float]]: ...
    def measure(self, name: str) -> float: ...


def modes_text(modes: Mapping[str, str | None]) -> str:
    """Working modes as one CSV field: ``leg=mode`` joined by ``;``, legs without a named
    mode left out (see :attr:`PoseResult.modes`)."""
    return ";".join(f"{leg}={mode}" for leg, mode in modes.items() if mode is not None)


_ASPECT_TOL = 1e-9  # |det| of the scaled actuation matrices below this: no sign


def _row_scaled_det(m: FloatArray) -> FloatArray:
    """det of square matrices (N, k, k) with each row scaled by its largest |entry| (a
    positive factor: the sign stays); 1 for k = 0."""
    if m.shape[-1] == 0:
        return np.ones(m.shape[0])
    size = np.max(np.abs(m), axis=-1, keepdims=True)
    return np.asarray(np.linalg.det(m / np.where(size > 0, size, 1.0)))


def aspect_signs(
    robot: Robot,
    pose: FloatArray,
    origin: FloatArray,
    actuation: FloatArray,
    joint_screws: FloatArray,
    legs: Sequence[int],
    constraint: FloatArray,
) -> npt.NDArray[np.int8]:
    """The sign (N,) (±1; 0 where it is not defined) of det(∂q_a/∂task), the Jacobian of
    the actuated joint values with respect to the task coordinates, at N assembled poses:
    which aspect of their working modes the poses are in, i.e. which assembly mode
    (Chablat and Wenger, ICRA 1998: A t + B q̇ = 0, so ∂q/∂task = −B⁻¹ A).

    ``actuation`` (N, n, 6): every actuation wrench, one per actuated joint, with that
    joint's screw in ``joint_screws`` (N, n, 6) and its leg's index in ``legs`` (n,),
    leg by leg in the robot's order of actuated joints; ``constraint`` (N, c, 6): every
    constraint wrench; moments about ``origin`` (N, 3). With t_j the platform twists of
    unit task rates (a coordinate the task leaves free solved so that no constraint
    wrench does work; one the declared motion keeps, still), A_kj = W_k ∘ t_j and, leg by
    leg, B_kl = W_k ∘ $_l: a wrench's sign, and any mix of a leg's actuation wrenches,
    cancel in sign(det A) · sign(det B). 0 where the actuated joints are not as many as
    the task coordinates, or |det| of A or of B (rows scaled) is below 1e-9."""
    n = pose.shape[0]
    if actuation.shape[1] != len(robot.task) or not len(robot.task):
        return np.zeros(n, dtype=np.int8)
    twists = pose_twists(pose, origin)
    task = twists[:, [POSE_COORDINATES.index(c) for c in robot.task]]
    ok = np.ones(n, dtype=bool)
    free = robot.free_pose()
    if free:
        if not constraint.shape[1]:
            return np.zeros(n, dtype=np.int8)
        # t_j = T_task e_j + T_free c_j with no constraint wrench doing work.
        lhs = reciprocal_products(constraint, twists[:, free])  # (N, c, f)
        rhs = -reciprocal_products(constraint, task)  # (N, c, task)
        c = np.linalg.pinv(lhs) @ rhs  # (N, f, task)
        ok &= np.max(np.abs(lhs @ c - rhs), axis=(1, 2)) <= 1e-9 * np.maximum(
            1.0, np.max(np.abs(rhs), axis=(1, 2))
        )
        task = task + np.einsum("nft,nfi->nti", c, twists[:, free])
    det_a = _row_scaled_det(reciprocal_products(actuation, task))
    det_b = np.ones(n)
    leg_of = np.asarray(legs)
    for leg in np.unique(leg_of):
        rows = np.flatnonzero(leg_of == leg)
        det_b = det_b * _row_scaled_det(
            reciprocal_products(actuation[:, rows], joint_screws[:, rows])
        )
    ok &= (np.abs(det_a) > _ASPECT_TOL) & (np.abs(det_b) > _ASPECT_TOL)
    return np.where(ok, np.sign(det_a) * np.sign(det_b), 0).astype(np.int8)


def aspect_sign(robot: Robot, assembly: Assembly, verdict: Verdict) -> int:
    """:func:`aspect_signs` of one assembled pose, from its verdict's actuation and
    constraint wrenches and its chains' actuated joint screws (0 where an actuated joint
    is not one screw)."""
    actuated = [j.name for j in robot.actuated_joints()]
    screws: dict[str, FloatArray] = {}
    for chain in assembly.chains:
        for js in chain.joints:
            if js.actuated and js.screws.shape[0] == 1:
                screws.setdefault(js.joint, js.screws[0])
    wrench: dict[str, tuple[int, FloatArray]] = {}
    for k, leg in enumerate(verdict.legs):
        for w in leg.actuation:
            if w.joint is not None:
                wrench[w.joint] = (k, w.screw)
    if set(screws) != set(actuated) or set(wrench) != set(actuated):
        return 0
    constraint = np.array([w.screw for leg in verdict.legs for w in leg.constraint])
    return int(
        aspect_signs(
            robot,
            assembly.pose[None],
            np.zeros((1, 3)),
            np.array([wrench[j][1] for j in actuated])[None],
            np.array([screws[j] for j in actuated])[None],
            [wrench[j][0] for j in actuated],
            constraint.reshape(1, -1, 6),
        )[0]
    )


def margin_measure(row: _Row, name: str) -> float:
    """A pose's margin measure (see :meth:`PoseResult.measure`), for any result row."""
    if row.status != "assembled":
        return float("nan")
    if name == "sigma_ratio":
        return float(row.sigma_ratio) if row.sigma_ratio is not None else float("nan")
    if name == "det":
        return abs(row.det) if row.det is not None else float("nan")
    units = {n: abs(unit) for n, (_, unit) in row.conditions().items()}
    if name == "condition":
        return min(units.values()) if units else float("nan")
    return units.get(name, float("nan"))


def passes_margin(row: _Row, measure: str, margin: float) -> bool:
    """A pose passes when assembled, regular, and its measure is at least the margin."""
    if row.status != "assembled" or row.kind != "none":
        return False
    value = row.measure(measure)
    return bool(np.isfinite(value) and value >= margin) if margin > 0 else True


def _structure_poses(robot: Robot) -> Iterator[dict[str, float]]:
    """The home pose, then seeded poses near it (a structure needs a regular pose)."""
    home = robot.home_task()
    yield home
    rng = np.random.default_rng(0)
    for _ in range(8):
        yield {
            name: value
            + 0.05 * (robot.length_scale if name in ("x", "y", "z") else 1.0) * rng.normal()
            for name, value in home.items()
        }


def invalid_result(
    task: dict[str, float], exc: Exception, actuators: dict[str, float] | None = None
) -> PoseResult:
    """The ``invalid`` result of a pose whose request or numerics failed with ``exc``."""
    message = str(exc)
    if isinstance(exc, NUMERIC_FAILURES):
        message = f"the computation failed at this pose ({message or 'numerical failure'})"
    return PoseResult(task, "invalid", message=message, actuators=actuators or {})


def _start(previous: PoseResult | None) -> Assembly | None:
    """The assembly a solve continues from: the previous pose's, when it was assembled."""
    if previous is None or previous.status != "assembled":
        return None
    return previous.assembly


class Analyzer:
    """Evaluates poses of one robot, following one working mode by continuation.

    Examples
    --------
    >>> from gcasing.model.loader import load
    >>> analyzer = Analyzer(load("robots/3-upu.yaml"))
    >>> result = analyzer.at_task({"z": 0.3})
    >>> result.status, result.kind, result.klass
    ('assembled', 'none', 'I')
    """

    def __init__(
        self,
        robot: Robot,
        *,
        tol: float = DEFAULT_SINGULAR_TOL,
        structure: Structure | None = None,
    ) -> None:
        """``structure``: the wrench structure when the caller has read it already (a
        mechanism derived anew at each pose keeps the first pose's)."""
        self.robot = robot
        self.tol = tol
        self.kinematics = Kinematics(robot)
        self._structure: Structure | None = structure
        self._reference_aspect: int | None = None
        self._motion_checked = robot.motion == "general"
        if not self._motion_checked:
            _ = self.structure  # a declared motion is checked at once, at the home assembly

    @property
    def structure(self) -> Structure | None:
        """The robot's wrench structure and class, read once at a regular pose: the
        home pose, or else the first regular one of a few seeded poses near it."""
        if self._structure is None:
            for task in _structure_poses(self.robot):
                assembly = self.kinematics.assemble(task)
                if not assembly.ok:
                    continue
                verdict = evaluate(self.robot, assembly, tol=self.tol)
                if not self._motion_checked:
                    check_motion(self.robot, verdict)
                    self._motion_checked = True
                if verdict.kind == "none":
                    klass = classify(self.robot, verdict).klass
                    self._structure = Structure.of(verdict, klass)
                    break
        return self._structure

    def evaluate(self, assembly: Assembly, previous: Verdict | None = None) -> Verdict:
        """The verdict of an assembly, with the robot's structure; at a leg singularity
        where a leg moves along a finite family with the platform fixed, the verdict of
        a continuum of assemblies (:func:`gcasing.verdict.results.with_free_motions`)."""
        verdict = evaluate(
            self.robot, assembly, tol=self.tol, previous=previous, structure=self.structure
        )
        if verdict.kind != "leg":
            return verdict
        tol = max(verdict.tolerance, verdict.accuracy)
        return with_free_motions(verdict, free_motions(self.kinematics, assembly, tol))

    def classify(self, verdict: Verdict) -> Classification:
        """The class of a verdict, the robot's structural class kept."""
        return classify(self.robot, verdict, structure=self.structure)

    def result_of(
        self,
        task: dict[str, float],
        assembly: Assembly,
        previous: PoseResult | None,
        actuators: dict[str, float] | None = None,
    ) -> PoseResult:
        """The result of an assembly (any status): its verdict with the robot's
        structure, following ``previous``'s orientation, and its class."""
        modes = self.modes_of(assembly)
        if not assembly.ok:
            return PoseResult(
                task,
                "unreachable",
                assembly,
                message=assembly.message,
                actuators=actuators or {},
                modes=modes,
                asked_modes=self.modes_of(),
            )
        before = previous.verdict if previous is not None else None
        verdict = self.evaluate(assembly, before)
        return PoseResult(
            task if actuators is None else assembly.task(self.robot),
            "assembled",
            assembly,
            verdict,
            self.classify(verdict),
            message=assembly.working_mode,
            actuators=actuators or {},
            modes=modes,
            asked_modes=self.modes_of(),
            assembly_mode=self._assembly_mode(assembly, verdict),
        )

    @property
    def reference_aspect(self) -> int:
        """:func:`aspect_sign` at the reference pose, in this robot's working modes (0 where
        it is singular there, or not defined)."""
        if self._reference_aspect is None:
            self._reference_aspect = 0
            at = self.robot.reference
            task = {n: float(at[POSE_COORDINATES.index(n)]) for n in self.robot.task}
            assembly = self.kinematics.assemble(task)
            if assembly.ok:
                verdict = self.evaluate(assembly)
                self._reference_aspect = aspect_sign(self.robot, assembly, verdict)
        return self._reference_aspect

    def _assembly_mode(self, assembly: Assembly, verdict: Verdict) -> str | None:
        if verdict.free_motions:
            return None  # a continuum of assemblies: each member has its own sign
        sign = aspect_sign(self.robot, assembly, verdict)
        if self._reference_aspect is None and np.array_equal(assembly.pose, self.robot.reference):
            self._reference_aspect = sign  # the reference pose itself: no second solve
        if sign == 0 or self.reference_aspect == 0:
            return None
        return "reference" if sign == self.reference_aspect else "other"

    def modes_of(self, assembly: Assembly | None = None) -> dict[str, str | None]:
        """Leg name → working mode of ``assembly`` (its own where named, else the
        declared one: the mode it was solved, or failed, in)."""
        named = assembly.modes if assembly is not None and assembly.modes else ()
        chosen = named or self.kinematics.declared_modes
        return {leg.name: m for leg, m in zip(self.robot.legs, chosen, strict=True)}

    def at_task(self, task: Mapping[str, float], previous: PoseResult | None = None) -> PoseResult:
        """Analyse the pose at task coordinates ``task`` (missing ones: home values)."""
        requested = {k: float(v) for k, v in task.items()}
        try:
            assembly = self.kinematics.assemble(requested, start=_start(previous))
            return self.result_of({**self.robot.home_task(), **requested}, assembly, previous)
        except POSE_FAILURES as exc:
            asked = self.modes_of()
            return dataclasses.replace(
                invalid_result(requested, exc), modes=asked, asked_modes=asked
            )

    def at_actuators(
        self, actuators: Mapping[str, float], previous: PoseResult | None = None
    ) -> PoseResult:
        """Analyse the pose the actuated joints reach at ``actuators`` (forward kinematics)."""
        values = {k: float(v) for k, v in actuators.items()}
        try:
            assembly = self.kinematics.assemble_actuators(values, start=_start(previous))
            return self.result_of({}, assembly, previous, actuators=values)
        except POSE_FAILURES as exc:
            return invalid_result({}, exc, values)

    def along(self, tasks: Iterable[Mapping[str, float] | GcasingError]) -> Iterator[PoseResult]:
        """Analyse poses in order, each starting from the previous one (continuation).

        An item that is an exception (a pose that could not be parsed) gives an
        ``invalid`` result and the path goes on.
        """
        previous: PoseResult | None = None
        for task in tasks:
            if isinstance(task, GcasingError):
                yield PoseResult({}, "invalid", message=str(task))
                continue
            result = self.at_task(task, previous)
            if result.status == "assembled":
                previous = result
            yield result

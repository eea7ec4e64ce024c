"""The Grassmann–Cayley side of a closed-loop file's check, and its loop groups alone.

A closed-loop file has a closure-Jacobian verdict at every closed configuration
(:mod:`gcasing.verdict.loopsing`); it has a Grassmann–Cayley result too where a base, a
platform and legs are found (:func:`gcasing.model.topology.find_topology`) and a robot is
derived from them with actuated joints (:class:`gcasing.model.topology_walk.GcaWalk`). Where
none is, this module says why in one line (a *note*), and the closure verdict stands
alone (``docs/closed-loops.md``, "Topology").

:func:`check_session` puts it together for a list of actuator values: the poses
mounted one after the other, the closure verdict at each, the derived robot's result
at each, and the loop groups alone.

A file whose loops fall into independent groups (:func:`gcasing.model.topology_groups.loop_groups`:
the two ankles of a biped, the two fingers of a hand) has each group analysed alone
too (:func:`analyse_groups`): the group's own mechanism
(:func:`gcasing.model.topology_groups.group_model`, its base the lowest body above its loops), its
closure verdict at each configuration of the whole file's poses, and its derived
robot's Grassmann–Cayley result where it has one (issue #22, item 7).

The functions return plain results; the command line renders them (:mod:`gcasing.cli`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from gcasing.model.topology import Topology
from gcasing.model.topology_groups import LoopGroup
from gcasing.model.topology_walk import GcaPose, GcaWalk
from gcasing.verdict.loopsession import LoopPose, LoopSession

if TYPE_CHECKING:
    from gcasing.model.loops import LoopModel
    from gcasing.verdict.analysis import PoseResult

__all__ = [
    "GroupResult",
    "LoopCheck",
    "analyse_groups",
    "check_session",
    "gca_passes",
    "gca_walker",
    "topology_or_note",
]

_CLOSURE_ONLY = "closure-Jacobian verdict only: "


def topology_or_note(
    lm: LoopModel,
    base: str | None = None,
    platform: str | None = None,
    point: str | None = None,
    *,
    strict: bool = False,
) -> tuple[Topology | None, str]:
    """The base, platform and legs of ``lm``, or None and the note saying why there are none.

    Parameters
    ----------
    lm : LoopModel
        The closed-loop mechanism.
    base, platform : str or None
        Link names (``--base``, ``--platform``); None: the root body, and the platform
        found (:func:`gcasing.model.topology.find_topology`).
    point : str or None
        A frame fixed to the platform whose origin is its reference point.
    strict : bool
        Raise instead of returning a note: when the user asked for the Grassmann–Cayley
        analysis (named a base, a platform, a reference point or a task), its absence
        is bad input.

    Returns
    -------
    topology : Topology or None
        The decomposition (:class:`gcasing.model.topology.Topology`), or None.
    note : str
        Empty with a topology; else one line: "closure-Jacobian verdict only: …" and
        the :class:`~gcasing.model.topology.TopologyError`'s problem.

    Raises
    ------
    TopologyError
        With ``strict``, when there is no decomposition.

    Examples
    --------
    >>> from pathlib import Path
    >>> import gcasing
    >>> from gcasing.model.loop_files import read_loop_model
    >>> data = Path(gcasing.__file__).parents[1] / "tests" / "data"
    >>> lm = read_loop_model(data / "example-parallel-robots" / "5bar_linkage" / "robot.urdf")
    >>> topo, note = topology_or_note(lm)
    >>> topo.base, topo.platform, note
    ('built', 'rod_2', '')
    >>> gripper = read_loop_model(data / "menagerie" / "robotiq_2f85" / "2f85.xml")
    >>> topology_or_note(gripper)[1][:60]
    'closure-Jacobian verdict only: the Grassmann-Cayley classes '
    """
    from gcasing.model.topology import TopologyError, find_topology

    try:
        return find_topology(lm, base, platform, point), ""
    except TopologyError as exc:
        if strict:
            raise
        return None, (
            _CLOSURE_ONLY + "the Grassmann-Cayley classes need a platform and its legs: "
            f"{exc.problem}"
        )


def gca_walker(
    session: LoopSession,
    topo: Topology | None,
    *,
    tol: float,
    task: Sequence[str] | None = None,
    note: str = "",
) -> tuple[GcaWalk | None, str]:
    """The Grassmann–Cayley walk of ``topo``, or None and the one line saying why.

    The walk's robot is derived at the session's mounted configuration
    (``session.start.q``, :class:`gcasing.model.topology_walk.GcaWalk`); where no robot can be
    derived (no ``topo``, no actuated joints, legs that make no robot) the closure
    verdict stands alone, and the exit code follows it.

    Parameters
    ----------
    session : LoopSession
        The mounted mechanism (:class:`gcasing.verdict.loopsession.LoopSession`).
    topo : Topology or None
        Its base, platform and legs (:func:`topology_or_note`), or None.
    tol : float
        The relative rank tolerance of the Grassmann–Cayley analysis (``--tolerance``;
        the session's, :attr:`LoopSession.tol`, where the file's precision raised it).
    task : sequence of str or None
        The user's task coordinates (default: the automatic choice,
        :func:`gcasing.model.topology_task.task_choice`).
    note : str
        The note returned when there is no ``topo`` (:func:`topology_or_note`'s).

    Returns
    -------
    walker : GcaWalk or None
        The walk, its first step taken at the mounted configuration; or None.
    note : str
        Empty with a walker; else one line, "closure-Jacobian verdict only: …".

    Raises
    ------
    GcasingError
        A task or reference point that does not fit the mechanism (bad input: the
        error's ``element`` is ``task`` or ``platform_point``).
    """
    from gcasing.errors import GcasingError

    if topo is None:
        return None, note
    if not session.model.actuated:
        return None, (
            _CLOSURE_ONLY + "the Grassmann-Cayley classes need actuated "
            f"joints, and the mechanism with base {topo.base} and platform {topo.platform} "
            "declares none (name them with --base and --actuated)"
        )
    try:
        # The session's rank tolerance when the file's precision raised it (a file
        # closed to its printed digits: its derived robot's screws are no closer).
        walker = GcaWalk(
            session.model, topo, tol=max(tol, session.tol), reference=session.start.q, task=task
        )
    except GcasingError as exc:
        if getattr(exc, "element", "") in ("task", "platform_point"):
            raise
        return None, (
            _CLOSURE_ONLY + "no Grassmann-Cayley robot derived with base "
            f"{topo.base} and platform {topo.platform}: {getattr(exc, 'problem', exc)}"
        )
    return walker, ""


def gca_passes(result: PoseResult, margin: float) -> bool:
    """Whether a derived robot's result at one pose passes ``margin``.

    Parameters
    ----------
    result : PoseResult
        :attr:`gcasing.model.topology_walk.GcaPose.result`.
    margin : float
        The smallest σ ratio that passes (:meth:`gcasing.verdict.analysis.PoseResult.passes`).

    Returns
    -------
    bool
        True when it passes, or when there is no result at this pose (status
        ``invalid``: its robot could not be derived there; the closure verdict
        decides).
    """
    return bool(result.status == "invalid" or result.passes("sigma_ratio", margin))


@dataclass(frozen=True)
class GroupResult:
    """One independent loop group of a closed-loop file, analysed alone.

    Attributes
    ----------
    index, count : int
        The group's number (from 1) and the number of groups, in file order.
    group : LoopGroup
        Its loops, base and joints (:class:`gcasing.model.topology_groups.LoopGroup`).
    session : LoopSession
        Its own mechanism (:func:`gcasing.model.topology_groups.group_model`) mounted where the
        whole file was, with its own generic ranks.
    poses : tuple of LoopPose
        Its closure verdict at each configuration of the whole file's poses (one per
        pose, in order; each with the whole pose's request and mounting).
    topo : Topology or None
        Its base (the group's), platform and legs, or None.
    first : GcaPose or None
        Its derived robot at the mounted configuration, or None when it has none.
    gca : tuple of GcaPose
        Its derived robot's result at each pose (empty without a robot).
    note : str
        Why there is no Grassmann–Cayley result (:func:`gca_walker`), else empty.
    """

    index: int
    count: int
    group: LoopGroup
    session: LoopSession
    poses: tuple[LoopPose, ...]
    topo: Topology | None
    first: GcaPose | None
    gca: tuple[GcaPose, ...]
    note: str

    def passes(self, margin: float) -> bool:
        """Every pose's closure verdict and every derived result pass ``margin``."""
        return _passes(self.poses, self.gca, margin)


def _passes(poses: Sequence[LoopPose], gca: Sequence[GcaPose], margin: float) -> bool:
    return all(p.passes(margin) for p in poses) and all(gca_passes(g.result, margin) for g in gca)


def analyse_groups(
    session: LoopSession, poses: Sequence[LoopPose], *, tol: float, underived: bool
) -> list[GroupResult]:
    """Each independent loop group of ``session``'s mechanism analysed alone.

    Parameters
    ----------
    session : LoopSession
        The whole file's mounted mechanism.
    poses : sequence of LoopPose
        The whole file's closed poses (status ``closed``); each group is judged at
        their configurations.
    tol : float
        The relative rank tolerance (``--tolerance``) of each group's closure verdict
        and Grassmann–Cayley analysis.
    underived : bool
        The whole file gave no derived robot: a single group whose base is not the
        root body is analysed alone then (its own base may give one).

    Returns
    -------
    list of GroupResult
        One per group (:func:`gcasing.model.topology_groups.loop_groups`, file order) when the file
        has several, or one under ``underived``; else empty. The whole file's task and
        reference point are not the groups': each group's task is chosen for it.

    Examples
    --------
    >>> from pathlib import Path
    >>> import gcasing
    >>> from gcasing.model.loop_files import read_loop_model
    >>> data = Path(gcasing.__file__).parents[1] / "tests" / "data"
    >>> lm = read_loop_model(data / "example-parallel-robots" / "cassie_like" / "robot.urdf")
    >>> session = LoopSession.open(lm)
    >>> poses = session.walk([{}])
    >>> groups = analyse_groups(session, poses, tol=1e-9, underived=False)
    >>> [(g.index, g.count, g.group.base) for g in groups]
    [(1, 2, 'tarsus'), (2, 2, 'tigh')]
    """
    from gcasing.model.topology_groups import group_model, loop_groups
    from gcasing.verdict.loopsing import generic_ranks

    lm = session.model
    groups = loop_groups(lm)
    if len(groups) < 2 and not (underived and groups and groups[0].base_joint != 0):
        return []
    out = []
    for k, group in enumerate(groups, start=1):
        sub = group_model(lm, group)
        generic = generic_ranks(sub, session.start.q, tol)
        sub_session = LoopSession(sub, session.start, generic, tol)
        rows = [sub_session.judged(pose.request, pose.mounting) for pose in poses]
        topo, note = topology_or_note(sub, group.base)
        walker, note = gca_walker(sub_session, topo, tol=tol, note=note)
        gca = [walker.step(p.mounting.q) for p in poses] if walker is not None else []
        first = walker.first.pose if walker is not None and walker.first is not None else None
        out.append(
            GroupResult(
                k, len(groups), group, sub_session, tuple(rows), topo, first, tuple(gca), note
            )
        )
    return out


@dataclass(frozen=True)
class LoopCheck:
    """A closed-loop file checked at a list of actuator values (:func:`check_session`).

    Attributes
    ----------
    session : LoopSession
        The mounted mechanism.
    poses : tuple of LoopPose
        Each request mounted nearest the previous one (every one closed), with its
        closure verdict.
    topo : Topology or None
        The base, platform and legs, or None.
    first : GcaPose or None
        The derived robot at the mounted configuration, or None when there is none.
    gca : tuple of GcaPose
        The derived robot's result at each pose (empty without a robot).
    note : str
        Why there is no Grassmann–Cayley result (:func:`gca_walker`), else empty.
    groups : tuple of GroupResult
        The independent loop groups analysed alone (:func:`analyse_groups`); empty
        when a base or a platform names one sub-mechanism.
    """

    session: LoopSession
    poses: tuple[LoopPose, ...]
    topo: Topology | None
    first: GcaPose | None
    gca: tuple[GcaPose, ...]
    note: str
    groups: tuple[GroupResult, ...]

    def passes(self, margin: float) -> bool:
        """Every pose, every derived result and every group pass ``margin``."""
        return _passes(self.poses, self.gca, margin) and all(g.passes(margin) for g in self.groups)


def check_session(
    session: LoopSession,
    requests: Sequence[dict[str, float]],
    *,
    tol: float,
    base: str | None = None,
    platform: str | None = None,
    point: str | None = None,
    task: Sequence[str] | None = None,
) -> LoopCheck:
    """The closure verdict and the Grassmann–Cayley result at each of ``requests``.

    Parameters
    ----------
    session : LoopSession
        The mounted mechanism (with ``base`` or ``platform`` named, the
        sub-mechanism between them, :func:`gcasing.model.topology_task.sub_mechanism`).
    requests : sequence of dict
        Actuator values (joint name to value, in the joint's unit); ``{}`` the mounted
        configuration. Each is mounted nearest the previous closed one
        (:meth:`gcasing.verdict.loopsession.LoopSession.walk`).
    tol : float
        The relative rank tolerance (``--tolerance``).
    base, platform, point : str or None
        The base and platform links and the platform's reference frame
        (:func:`topology_or_note`).
    task : sequence of str or None
        The task coordinates (default: the automatic choice).

    Returns
    -------
    LoopCheck
        The poses, the derived robot's results (with the note saying why there are
        none) and the loop groups alone.

    Raises
    ------
    MountingError
        A request that does not close.
    TopologyError, GcasingError
        When a base, platform, reference point or task was named and gives no derived
        robot (:func:`topology_or_note`, :func:`gca_walker`).

    Examples
    --------
    >>> from pathlib import Path
    >>> import gcasing
    >>> from gcasing.model.loop_files import read_loop_model
    >>> data = Path(gcasing.__file__).parents[1] / "tests" / "data"
    >>> lm = read_loop_model(data / "example-parallel-robots" / "5bar_linkage" / "robot.urdf")
    >>> check = check_session(LoopSession.open(lm), [{}], tol=1e-9)
    >>> check.first.derived.robot.name is not None, len(check.gca), check.groups
    (True, 1, ())
    """
    from gcasing.model.mounting import MountingError

    poses = session.walk(list(requests))
    for pose in poses:
        if pose.status != "closed":
            raise MountingError(pose.message)
    asked = (base, platform, point, task)
    topo, note = topology_or_note(
        session.model, base, platform, point, strict=any(x is not None for x in asked)
    )
    walker, note = gca_walker(session, topo, tol=tol, task=task, note=note)
    gca = [walker.step(p.mounting.q) for p in poses] if walker is not None else []
    whole = base is None and platform is None  # else one sub-mechanism is named
    groups = analyse_groups(session, poses, tol=tol, underived=walker is None) if whole else []
    first = walker.first.pose if walker is not None and walker.first is not None else None
    return LoopCheck(session, tuple(poses), topo, first, tuple(gca), note, tuple(groups))

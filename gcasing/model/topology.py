"""From a closed-loop file's tree and cuts to a base, a platform and legs: a :class:`Robot`.

A closed-loop file (:mod:`gcasing.model.loops`) is a tree with cut loops; the
Grassmann–Cayley analysis (Sec. V of the paper: the legs' governing lines from
serial chains between a base and a platform) needs the mechanism as a base, a
platform and legs. The rules (``docs/closed-loops.md``, "Topology"):

- the *side body* of a loop end is the body carrying its frame, less the cut bodies
  and virtual links above it (:func:`gcasing.verdict.loop_jacobian.cut_joints`): the body that
  cut is idly attached to;
- the *platform* is a body that is a side body of every loop (the first loop's side
  ``a`` when both qualify) and no input link (one that the actuators alone place: a
  crank; :func:`_input_link`), or the one named (``--platform LINK``); the *base* the
  root body, or the one named (``--base LINK``); only the loops closing onto the
  platform from below the base count, the other joints are held where they are;
- the legs: the tree path from the base to the platform (rigid end), then one per
  loop: from the base down to the cut, through it, and up to the platform (the joints
  above the platform-side cut, traversed towards the platform, turned round). A
  ``6d`` cut whose two sides end with the same revolute axis is one revolute at the
  cut (the other one is its duplicate, left out); a ``3d`` cut is a spherical joint
  at the cut point;
- consecutive revolutes whose axes meet in one point merge into a U (two) or an S
  (three); a revolute whose axis goes through the meeting points of the groups on
  both of its sides is a rod's idle spin, left out; a ball at the platform end of a
  leg (three axes, or two and a spin through it) is a spherical end there.

The robot's world is the base frame, its platform frame the platform link's frame,
its reference and home the closed configuration given (every joint value 0 there);
it is built by :func:`gcasing.model.loader.load_description` from a description (one loader).

This module finds the base and the platform (:func:`find_topology`) and holds the
helpers on the tree; the legs' lines are :mod:`gcasing.model.topology_legs`, the
derived robot :mod:`gcasing.model.topology_robot` (:func:`~gcasing.model.topology_robot.derive`),
its task and sub-mechanism :mod:`gcasing.model.topology_task`, the loop groups
:mod:`gcasing.model.topology_groups`, and the Grassmann–Cayley analysis along closed
configurations :mod:`gcasing.model.topology_walk`.
"""

from __future__ import annotations

from dataclasses import dataclass

from gcasing.errors import DescriptionError
from gcasing.model.loop_parts import Loop
from gcasing.model.loops import LoopModel

__all__ = ["Topology", "TopologyError", "find_topology"]


class TopologyError(DescriptionError):
    """No base/platform/legs decomposition of a closed-loop file (one line)."""


@dataclass(frozen=True)
class Topology:
    """A base, a platform and the loops that close onto it.

    ``base`` and ``platform`` are link (body frame) names, ``base_joint`` and
    ``platform_joint`` their Pinocchio joint ids (0: the root); ``loops`` the loops
    that give legs; ``ignored`` the other loops with the reason; ``automatic`` when
    the platform was found rather than named; ``alternatives`` other bodies that would
    do as platform; ``point`` the frame whose origin is the platform's reference
    point (the task's x, y, z; default the platform's own origin).
    """

    base: str
    platform: str
    base_joint: int
    platform_joint: int
    loops: tuple[Loop, ...]
    ignored: tuple[str, ...]
    automatic: bool
    alternatives: tuple[str, ...] = ()
    point: str | None = None


# --- the tree ----------------------------------------------------------------------------


def _body_frame(lm: LoopModel, link: str, option: str) -> int:
    import pinocchio as pin

    m = lm.model
    bodies = [str(f.name) for f in m.frames if f.type == pin.FrameType.BODY]
    if link not in bodies:
        from gcasing.model.loops import _suggest

        raise TopologyError(f"{option}: no link {link!r}{_suggest(link, bodies)}", file=lm.path)
    return int(m.getFrameId(link, pin.FrameType.BODY))


def _link_of(lm: LoopModel, joint: int) -> str:
    import pinocchio as pin

    for f in lm.model.frames:
        if f.type == pin.FrameType.BODY and int(f.parentJoint) == joint:
            return str(f.name)
    return str(lm.model.names[joint])


def _ancestors(lm: LoopModel, joint: int) -> list[int]:
    """``joint`` and its ancestors up to the root (0), in that order."""
    out = [joint]
    while out[-1] != 0:
        out.append(int(lm.model.parents[out[-1]]))
    return out


def _below(lm: LoopModel, joint: int, top: int) -> bool:
    """``joint``'s body is ``top``'s or below it."""
    return top in _ancestors(lm, joint)


def _side_body(lm: LoopModel, frame: str, cut: set[str]) -> int:
    body = int(lm.model.frames[lm.frame_ids[frame]].parentJoint)
    while body != 0 and str(lm.model.names[body]) in cut:
        body = int(lm.model.parents[body])
    return body


def _sides(lm: LoopModel, named: int = 0) -> list[tuple[int, int]]:
    """Each loop's side bodies; a ``named`` (platform) body is never a cut body."""
    from gcasing.verdict.loop_jacobian import cut_joints

    cut = cut_joints(lm) - {str(lm.model.names[named])}
    return [(_side_body(lm, x.frame_a, cut), _side_body(lm, x.frame_b, cut)) for x in lm.loops]


def candidates(lm: LoopModel) -> list[str]:
    """The links on one side of a loop (less cut bodies): where a platform can be."""
    out: list[str] = []
    for pair in _sides(lm):
        for body in pair:
            name = _link_of(lm, body)
            if body != 0 and name not in out:
                out.append(name)
    return out


def _input_link(lm: LoopModel, base_joint: int, body: int) -> bool:
    """Whether ``body`` is an input link: every joint that moves between the base and
    it is actuated, so the actuators alone place it (a crank of the planar 5-bar),
    whatever the loops do. The platform is what the loops close onto, the output of
    the mechanism: an input link is never chosen as one (a 5-bar whose tree ends its
    loop on a crank had a derived leg of the motor alone, and a false ``leg``
    singularity at every pose)."""
    moving = _moving(lm, _path(lm, base_joint, body))
    return bool(moving) and all(str(lm.model.names[j]) in lm.actuated for j in moving)


def _common(lm: LoopModel, sides: list[tuple[int, int]], base_joint: int) -> set[int]:
    """The bodies below the base on one side of every loop."""
    common = set(sides[0])
    for pair in sides[1:]:
        common &= set(pair)
    return {b for b in common if b != base_joint and _below(lm, b, base_joint)}


def _refusal(lm: LoopModel, why: str) -> TopologyError:
    return TopologyError(
        f"{why}: name one with --platform LINK; candidate bodies: {', '.join(candidates(lm))}",
        file=lm.path,
    )


def find_topology(
    lm: LoopModel,
    base: str | None = None,
    platform: str | None = None,
    point: str | None = None,
) -> Topology:
    """The base, the platform and the loops that close onto it (module docstring);
    ``point`` a frame fixed to the platform whose origin is its reference point.

    Raises :class:`TopologyError` (one line) when no platform is found or the named
    one does not make legs.
    """
    m = lm.model
    if not lm.loops:
        raise TopologyError(
            "no loop closes onto a platform (its constraints are couplings of joint "
            "values alone, or none)",
            file=lm.path,
        )
    base_joint = 0 if base is None else int(m.frames[_body_frame(lm, base, "--base")].parentJoint)
    base_name = _link_of(lm, 0) if base is None else base
    named = 0
    if platform is not None:
        named = int(m.frames[_body_frame(lm, platform, "--platform")].parentJoint)
    sides = _sides(lm, named)
    automatic = platform is None
    alternatives: list[str] = []
    if platform is None:
        common = _common(lm, sides, base_joint)
        cranks = {b for b in common if _input_link(lm, base_joint, b)}
        if not common - cranks:
            why = "no body is on one side of every loop (no platform)"
            if cranks:
                names = ", ".join(sorted(_link_of(lm, b) for b in cranks))
                why += f"; {names} only follow the actuators (an input link is no platform)"
            raise _refusal(lm, why)
        common -= cranks
        order = [b for b in sides[0] if b in common]
        platform_joint = order[0]
        platform_name = _link_of(lm, platform_joint)
        alternatives = [_link_of(lm, b) for b in order[1:]]
    else:
        frame = _body_frame(lm, platform, "--platform")
        platform_joint = int(m.frames[frame].parentJoint)
        platform_name = platform
    if platform_joint == base_joint or not _below(lm, platform_joint, base_joint):
        raise _refusal(lm, f"platform {platform_name!r} is not below base {base_name!r}")
    used, ignored = [], []
    for loop, (a, b) in zip(lm.loops, sides, strict=True):
        ends = [x for x in (a, b) if _below(lm, x, base_joint)]
        on_platform = [x for x in ends if _below(lm, x, platform_joint)]
        if len(ends) < 2:
            ignored.append(f"{loop.name} (outside the mechanism below {base_name!r})")
        elif len(on_platform) == 2:
            ignored.append(f"{loop.name} (beyond the platform)")
        elif not on_platform:
            raise _refusal(
                lm,
                f"{loop.name} ties {_link_of(lm, a)!r} to {_link_of(lm, b)!r}, not to "
                f"platform {platform_name!r}",
            )
        else:
            used.append(loop)
    if point is not None:
        _point_joints(lm, point, platform_joint, platform_name)
    return Topology(
        base_name,
        platform_name,
        base_joint,
        platform_joint,
        tuple(used),
        tuple(ignored),
        automatic,
        tuple(alternatives),
        point,
    )


def _point_joints(lm: LoopModel, point: str, platform_joint: int, platform: str) -> list[int]:
    """The joints between the platform and the frame ``point`` (none when the frame is
    on the platform): a one-line TopologyError when the frame is not beyond it."""
    import pinocchio as pin

    m = lm.model
    names = [*lm.frame_ids, *(str(f.name) for f in m.frames if f.type != pin.FrameType.JOINT)]
    if point not in names:
        from gcasing.model.loops import _suggest

        raise TopologyError(
            f"platform point: no frame {point!r}{_suggest(point, names)}",
            file=lm.path,
            element="platform_point",
        )
    joint = int(m.frames[_frame_id(lm, point)].parentJoint)
    if not _below(lm, joint, platform_joint):
        raise TopologyError(
            f"platform point {point!r} is not on platform {platform!r}",
            file=lm.path,
            element="platform_point",
        )
    return _path(lm, platform_joint, joint)


# --- independent loop groups -------------------------------------------------------------


# --- the legs ----------------------------------------------------------------------------


# --- task coordinates --------------------------------------------------------------------


# --- the robot ---------------------------------------------------------------------------


# --- the Grassmann–Cayley analysis along closed configurations ---------------------------


def _path(lm: LoopModel, top: int, body: int) -> list[int]:
    """The joints from ``top``'s body down to ``body`` (tree order)."""
    chain = _ancestors(lm, body)
    return list(reversed(chain[: chain.index(top)]))


def _moving(lm: LoopModel, path: list[int]) -> list[int]:
    """The joints of ``path`` that move (held ones are rigid, :attr:`LoopModel.held`)."""
    return [j for j in path if str(lm.model.names[j]) in lm.columns]


def _frame_id(lm: LoopModel, name: str) -> int:
    """A loop frame's id, else the body frame's (an MJCF joint frame shares its body's
    name)."""
    import pinocchio as pin

    if name in lm.frame_ids:
        return lm.frame_ids[name]
    return int(lm.model.getFrameId(name, pin.FrameType.BODY))

"""Independent loop groups of a closed-loop file: loops that share no moving joint.

A file whose loops close separate sub-mechanisms (the ankles of a biped, the fingers of
a hand) has several groups (:func:`loop_groups`: loops whose chains share a moving
joint, or are tied by a coupling, are one :class:`LoopGroup`); :func:`group_model` is
the mechanism of one group alone (``docs/closed-loops.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

from gcasing.model.loop_parts import Loop
from gcasing.model.loops import LoopModel
from gcasing.model.topology import _ancestors, _link_of, _moving, _path

__all__ = ["LoopGroup", "group_model", "loop_groups"]


@dataclass(frozen=True)
class LoopGroup:
    """Loops that share moving joints, and the body they all hang below.

    ``loops`` the group's loops; ``base`` and ``base_joint`` the lowest body above
    every one of them (the common ancestor of their frames' bodies: a biped's ankle
    group hangs below its tarsus); ``joints`` the moving joints between it and the
    loops' frames (the group's own mechanism)."""

    loops: tuple[Loop, ...]
    base: str
    base_joint: int
    joints: tuple[str, ...]


def _loop_chain(lm: LoopModel, loop: Loop) -> tuple[int, list[int]]:
    """The lowest body above both frames of ``loop``, and the moving joints from it down
    to each frame's body."""
    m = lm.model
    a = int(m.frames[lm.frame_ids[loop.frame_a]].parentJoint)
    b = int(m.frames[lm.frame_ids[loop.frame_b]].parentJoint)
    above_b = _ancestors(lm, b)
    top = next(x for x in _ancestors(lm, a) if x in above_b)
    return top, _moving(lm, _path(lm, top, a)) + _moving(lm, _path(lm, top, b))


def _tied(lm: LoopModel, names: set[str]) -> set[str]:
    """``names`` with every joint a coupling or a multi-joint actuator (a fixed or
    spatial tendon's) ties to them, transitively: joints that cannot move apart, or
    that one actuator drives together."""
    out = set(names)
    while True:
        grown = lm.coupled(out)
        for actuator in lm.actuator_forms:
            driven = {j for j, _ in actuator.joints}
            if len(driven) > 1 and driven & grown:
                grown |= driven
        if grown == out:
            return out
        out = grown


def loop_groups(lm: LoopModel) -> list[LoopGroup]:
    """The independent sub-mechanisms of a closed-loop file: loops whose chains (the
    moving joints from the lowest body above a loop's two frames down to them) share a
    joint, or are tied by a coupling or one actuator (:func:`_tied`: the 2F-85's two
    fingers, coupled by a ``<joint>`` equality and driven by one tendon), are in one
    group (transitively); loops that share none, the two ankles of a biped, are in
    separate groups, each of which can be analysed alone. In file order of their first
    loop. A group's joints include every joint tied to them (held, a coupling would
    lock its partner)."""
    names = lm.model.names
    chains = [_loop_chain(lm, loop) for loop in lm.loops]
    tied = [_tied(lm, {str(names[j]) for j in chain}) for _, chain in chains]
    group = list(range(len(chains)))

    def root(i: int) -> int:
        while group[i] != i:
            i = group[i]
        return i

    for i in range(len(chains)):
        for j in range(i):
            if tied[i] & tied[j]:
                group[root(i)] = root(j)
    members: dict[int, list[int]] = {}
    for i in range(len(chains)):
        members.setdefault(root(i), []).append(i)
    out = []
    for indices in members.values():
        tops = [chains[i][0] for i in indices]
        common = _ancestors(lm, tops[0])
        for top in tops[1:]:
            above = _ancestors(lm, top)
            common = [x for x in common if x in above]
        base = common[0]
        joints = {str(names[j]) for i in indices for j in chains[i][1]}
        for top in tops:  # the joints between the group's base and each loop's top
            joints |= {str(names[j]) for j in _moving(lm, _path(lm, base, top))}
        joints = _tied(lm, joints)
        out.append(
            LoopGroup(
                tuple(lm.loops[i] for i in indices),
                _link_of(lm, base),
                base,
                tuple(j for j in lm.joints if j in joints),
            )
        )
    return out


def group_model(lm: LoopModel, group: LoopGroup) -> LoopModel:
    """The mechanism of ``group`` alone (:func:`gcasing.model.loop_actuation.sub_model`):
    its joints less the springs (held rigid, as in a sub-mechanism named with ``--base``:
    :func:`sub_mechanism`), its loops, the file's actuated joints among its joints;
    every other joint held where it is."""
    from gcasing.model.loop_actuation import sub_model

    joints = [j for j in group.joints if j not in lm.springs]
    return sub_model(lm, joints, group.loops, [j for j in lm.actuated if j in joints])

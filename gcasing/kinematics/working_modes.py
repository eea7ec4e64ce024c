"""The working modes of assemblies: which closed-form solution each leg is in.

:class:`_WorkingModes`, mixed into :class:`gcasing.kinematics.assembly.Kinematics`,
names the working mode of each leg that has a closed form
(:class:`gcasing.kinematics.legs.ClosedForm`) at a configuration (:meth:`modes_of`,
:meth:`mode_indices`: the solution it is, within ``_MODE_GAP``), checks a description's
declared modes, and brings a numeric solve that lands in another mode back into the
declared one (:meth:`_in_mode`; docs/conventions.md, "Working modes").
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.kinematics import legs
from gcasing.kinematics.assembled import Assembly
from gcasing.kinematics.legs import ClosedForm
from gcasing.model.robot import Robot
from gcasing.text import shown

_MODE_GAP = 1e-6  # a configuration this near a closed-form solution is in its working mode


class _WorkingModes:
    """The working modes of assemblies, mixed into
    :class:`gcasing.kinematics.assembly.Kinematics` (whose robot, closed forms and
    numeric solve it reads: the attributes and method declared here)."""

    robot: Robot
    leg_modes: ClosedForm | None
    declared_modes: tuple[str | None, ...]
    _mode_legs: list[int]

    # Kinematics's own (gcasing.kinematics.assembly), called here.
    def solve(
        self,
        q: FloatArray,
        pose: FloatArray,
        *,
        free_pose: list[int],
        fixed_columns: list[int],
        tol: float,
        refine: bool = True,
    ) -> Assembly:
        raise NotImplementedError

    def _mode_layout(self) -> list[int]:
        """The robot leg of each solver of ``self.leg_modes``; a leg declaring a ``mode``
        without a closed form is an error (it has no named working modes)."""
        solved = [] if self.leg_modes is None else [s.leg.name for s in self.leg_modes.solvers]
        for leg in self.robot.legs:
            if leg.mode is not None and leg.name not in solved:
                raise legs.mode_error(
                    self.robot,
                    leg,
                    f"{shown(leg.mode)!r} names a working mode, but this leg has no "
                    "closed-form inverse kinematics, whose solutions the modes name "
                    '(docs/conventions.md, "Closed-form legs")',
                )
        names = [leg.name for leg in self.robot.legs]
        return [names.index(n) for n in solved]

    def _modes_by_leg(self, labels: Sequence[str | None] | None) -> tuple[str | None, ...]:
        out: list[str | None] = [None] * len(self.robot.legs)
        for leg, label in zip(self._mode_legs, labels or (), strict=False):
            out[leg] = label
        return tuple(out)

    def modes_of(self, pose: FloatArray, q: FloatArray) -> tuple[str | None, ...]:
        """Per leg, the working mode configuration ``q`` is in at the full platform pose
        ``pose`` (the name of the closed-form solution it is, to 1e-6 in the distance of
        :meth:`gcasing.kinematics.legs.ClosedForm.identify`); ``None`` for a leg without a closed
        form, or where ``q`` is none of its solutions."""
        if self.leg_modes is None:
            return self._modes_by_leg(None)
        index = self.mode_indices(pose[None], q[None])[0]
        return self._modes_by_leg(
            tuple(
                s.modes[k] if k >= 0 else None
                for s, k in zip(self.leg_modes.solvers, index.tolist(), strict=True)
            )
        )

    def mode_indices(self, pose: FloatArray, q: FloatArray) -> npt.NDArray[np.intp]:
        """The working mode (N, solvers) of each solver's leg of ``self.leg_modes`` at
        configurations ``q`` (N, nq) of full platform poses ``pose`` (N, 6): the index of
        the closed-form solution ``q`` is, to 1e-6 in the distance of
        :meth:`gcasing.kinematics.legs.ClosedForm.identify`; -1 where it is none of them."""
        assert self.leg_modes is not None
        index, gap = self.leg_modes.identify(pose, q)
        return np.asarray(np.where(gap <= _MODE_GAP, index, -1), dtype=np.intp)

    def in_declared_modes(self, pose: FloatArray, q: FloatArray) -> npt.NDArray[np.bool_]:
        """Where configurations ``q`` (N, nq) at poses ``pose`` (N, 6) have every leg that
        names its working modes in its declared one (:attr:`declared_modes`)."""
        if self.leg_modes is None:
            return np.ones(len(q), dtype=bool)
        return np.asarray(np.all(self.mode_indices(pose, q) == self.leg_modes.mode, axis=1))

    def _in_mode(self, result: Assembly, tol: float) -> Assembly:
        """``result`` (a numeric solve) with its working modes named; where a leg is in
        another mode than its declared one, solved again from that leg's declared-mode
        configuration at the same pose. Reported unreachable when the declared mode has
        no real solution there; kept, with a note, when the solve from it does not stay
        in it."""
        if not result.ok:
            return result
        if self.leg_modes is None:
            return dataclasses.replace(result, modes=self.declared_modes)
        modes = self.modes_of(result.pose, result.q)
        off = [i for i, m in enumerate(modes) if m != self.declared_modes[i]]
        if not off:
            return dataclasses.replace(result, modes=modes)
        q, reached = self.leg_modes.place(result.pose[None], result.q[None])
        solver_of = {leg: k for k, leg in enumerate(self._mode_legs)}
        missing = [i for i in off if not reached[0, solver_of[i]]]
        if missing:
            leg = self.robot.legs[missing[0]]
            return dataclasses.replace(
                result,
                status="unreachable",
                chains=(),
                modes=modes,
                message=(
                    f"leg {shown(leg.name)!r} does not reach this pose in its working mode "
                    f"{self.declared_modes[missing[0]]} (it does in "
                    f"{modes[missing[0]] or 'another'})"
                ),
            )
        again = self.solve(
            q[0], result.pose, free_pose=self.robot.free_pose(), fixed_columns=[], tol=tol
        )
        if again.ok:
            now = self.modes_of(again.pose, again.q)
            if now == self.declared_modes:
                return dataclasses.replace(again, modes=now)
        legs_off = ", ".join(
            f"leg {shown(self.robot.legs[i].name)!r} in {modes[i] or 'none of its modes'} "
            f"(declared {self.declared_modes[i]})"
            for i in off
        )
        note = (
            f"working mode: assembled with {legs_off}: the solve from the declared modes "
            "does not stay in them"
        )
        return dataclasses.replace(result, modes=modes, working_mode=note)

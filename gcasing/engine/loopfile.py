"""A closed-loop file as the commands read it: the options the command line and a
mechanism file (:mod:`gcasing.model.mechanism`) give for it (:class:`LoopArgs`), the file
read and mounted (:func:`open_session`, a :class:`gcasing.verdict.loopsession.LoopSession`),
its base, platform and legs (:func:`loop_topology`), and ``check``'s computation
(:func:`check_loop_file`); the command line renders the results.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any


def is_loop_file(path: Path) -> bool:
    """A closed-loop file (.urdf, .xml, .xacro) or a mechanism file naming one
    (:mod:`gcasing.model.mechanism`)."""
    from gcasing.io.inputs import LOOP_SUFFIXES
    from gcasing.model.mechanism import is_mechanism_file

    return path.suffix.lower() in LOOP_SUFFIXES or is_mechanism_file(path)


@dataclass(frozen=True)
class LoopOptions:
    """The command line's options of closed-loop files (``--loops``, ``--configuration``,
    ``--base``, ``--platform``, ``--actuated``, ``--keyframe``, ``--closure-tolerance``;
    None: not given)."""

    loops: Path | None = None
    configuration: str | None = None
    base: str | None = None
    platform: str | None = None
    actuated: str | None = None
    keyframe: str | None = None
    closure_tolerance: float | None = None


@dataclass(frozen=True)
class LoopArgs:
    """What the command line and a mechanism file (:mod:`gcasing.model.mechanism`) say about
    one closed-loop file: an option given on the command line wins over the file."""

    file: Path
    loops: Path | None = None
    configuration: str | dict[str, float] | None = None
    base: str | None = None
    platform: str | None = None
    point: str | None = None
    actuated: str | None = None
    task: tuple[str, ...] | None = None
    margin: float = 0.0
    notes: str = ""
    mechanism: Path | None = None
    keyframe: str | None = None


def loop_args(
    path: Path,
    loops: Path | None = None,
    configuration: str | None = None,
    base: str | None = None,
    platform: str | None = None,
    actuated: str | None = None,
    margin: float | None = None,
    keyframe: str | None = None,
) -> LoopArgs:
    """The options for one closed-loop file, read with its mechanism file if it is one
    (a ``margin`` of None: not given on the command line)."""
    from gcasing.model.mechanism import is_mechanism_file, read_mechanism

    if not is_mechanism_file(path):
        given = 0.0 if margin is None else margin
        return LoopArgs(
            path,
            loops,
            configuration,
            base,
            platform,
            None,
            actuated,
            None,
            given,
            keyframe=keyframe,
        )
    spec = read_mechanism(path)
    return LoopArgs(
        file=spec.file,
        loops=loops or spec.loops,
        configuration=configuration if configuration is not None else spec.configuration,
        base=base or spec.base,
        platform=platform or spec.platform,
        point=spec.platform_point,
        actuated=actuated
        if actuated is not None
        else (",".join(spec.actuated) if spec.actuated is not None else None),
        task=spec.task,
        margin=margin if margin is not None else (spec.margin or 0.0),
        notes=spec.notes,
        mechanism=path,
        keyframe=keyframe if keyframe is not None else spec.keyframe,
    )


def open_session(
    args: LoopArgs,
    tolerance: float,
    closure_tolerance: float | None = None,
    warn: Callable[[str], None] = lambda message: None,
) -> Any:
    """A closed-loop file read (:mod:`gcasing.model.loops`) and mounted nearest its
    configuration (``--configuration``) to ``--closure-tolerance`` (default: the file's
    printed precision, :mod:`gcasing.model.precision`), with its generic ranks; with
    ``--base`` or ``--platform`` named, the sub-mechanism of that base and platform
    alone (:func:`gcasing.model.topology_task.sub_mechanism`, actuated by ``--actuated`` when
    given). The file's warnings go to ``warn``."""
    from gcasing.io.poses import PoseInputError, _values
    from gcasing.model.loop_files import read_loop_model
    from gcasing.model.precision import closure_tolerance as tolerance_of
    from gcasing.model.topology import find_topology
    from gcasing.model.topology_task import sub_mechanism
    from gcasing.verdict.loopsession import LoopSession

    lm = read_loop_model(args.file, args.loops)
    for warning in lm.warnings:
        warn(warning)
    base, platform, actuated = args.base, args.platform, args.actuated
    if base is None and platform is None and actuated is not None:
        # The whole mechanism, actuated by --actuated: only for a file that declares none.
        if lm.actuator_names:
            raise PoseInputError(
                "--actuated names a sub-mechanism's actuators, or those of a file that "
                f"declares none ({args.file.name} declares "
                f"{', '.join(lm.actuator_names)}): give --base"
            )
        from gcasing.model.loop_actuation import sub_model

        lm = sub_model(
            lm, lm.joints, lm.loops, [x.strip() for x in actuated.split(",") if x.strip()]
        )
    q0 = None if args.keyframe is None else lm.keyframe(args.keyframe)
    origin = "the file's configuration" if q0 is None else f"keyframe {args.keyframe!r}"
    configuration = args.configuration
    if configuration is not None:
        names = lm.configuration_names()
        if isinstance(configuration, str):
            values = _values(configuration, names, "--configuration")
        else:
            from gcasing.errors import DescriptionError, did_you_mean

            for name in configuration:
                if name not in names:
                    raise DescriptionError(
                        f"no joint coordinate {name!r} in {args.file.name}"
                        + did_you_mean(name, names),
                        file=str(args.mechanism),
                        element=f"configuration.{name}",
                    )
            values = configuration
        q0 = lm.configuration(values, q0)
    closure = tolerance_of(lm, closure_tolerance)
    session = LoopSession.open(lm, q0, tol=tolerance, origin=origin, closure=closure)
    if base is None and platform is None:
        return session
    topo = find_topology(lm, base, platform)
    chosen = None if actuated is None else [x.strip() for x in actuated.split(",") if x.strip()]
    if chosen is not None and not chosen:
        raise PoseInputError(f"--actuated {actuated!r}: names no joint")
    return LoopSession.open(
        sub_mechanism(lm, topo, chosen),
        session.start.q,
        tol=tolerance,
        origin=origin,
        closure=closure,
    )


def loop_topology(session: Any, args: LoopArgs) -> tuple[Any, str]:
    """The base/platform/legs of a closed-loop file, or None and the note saying why
    (:func:`gcasing.verdict.loopgroups.topology_or_note`; an error when a base, platform,
    reference point or task was asked for)."""
    from gcasing.verdict.loopgroups import topology_or_note

    asked = (args.base, args.platform, args.point, args.task)
    return topology_or_note(
        session.model,
        args.base,
        args.platform,
        args.point,
        strict=any(x is not None for x in asked),
    )


def gca_record(pose: Any) -> dict[str, Any]:
    """A walked pose's GCA result as a JSON row's ``gca``: the result, and whether the
    task still determines the platform's motion there."""
    return {**pose.result.to_dict(), "task_determined": pose.task_determined}


def mechanism_document(args: LoopArgs) -> dict[str, Any]:
    """A mechanism file's keys in a JSON document (none for a bare closed-loop file)."""
    if args.mechanism is None:
        return {}
    return {"mechanism": str(args.mechanism), "notes": args.notes, "margin": args.margin}


def check_loop_file(
    path: Path,
    actuators: list[str] | None,
    options: LoopOptions,
    *,
    tolerance: float,
    margin: float | None = None,
    warn: Callable[[str], None] = lambda message: None,
) -> tuple[LoopArgs, Any]:
    """``check`` of one closed-loop file: the mounted configuration, or each
    ``--actuators`` value mounted nearest the previous one; the closure-Jacobian
    verdict, and the Grassmann-Cayley result of the derived robot when the file has a
    platform (:func:`gcasing.verdict.loopgroups.check_session`, a ``LoopCheck``). Returns
    the file's options and the result."""
    from gcasing.io.poses import _values
    from gcasing.verdict.loopgroups import check_session

    o = options
    args = loop_args(
        path, o.loops, o.configuration, o.base, o.platform, o.actuated, margin, o.keyframe
    )
    session = open_session(args, tolerance, o.closure_tolerance, warn)
    names = list(session.model.coordinates())
    requests = [_values(text, names, "--actuators") for text in actuators or []] or [{}]
    result = check_session(
        session,
        requests,
        tol=tolerance,
        base=args.base,
        platform=args.platform,
        point=args.point,
        task=args.task,
    )
    return args, result

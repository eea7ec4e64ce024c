"""MuJoCo's own count of a model's closed-loop mobility: an oracle for gcasing's MJCF reader.

It uses MuJoCo alone (no gcasing code). The model is compiled without its mesh files
(:func:`spec_without_files`), put at a configuration (its ``qpos0`` or a named keyframe),
optionally closed by Gauss–Newton steps on MuJoCo's own equality residuals, and
``mj_forward`` is run with contacts disabled. The equality-constraint rows of the
constraint Jacobian ``efc_J`` (``efc_type == mjCNSTR_EQUALITY``: every ``connect``,
``weld``, ``joint`` and ``tendon`` equality, couplings included) are taken, the columns
of free joints are dropped (gcasing holds a floating base fixed: the loops are
internal), and

    nullity = nv' − rank(J_eq),

with ``nv'`` the remaining degrees of freedom and the rank the number of singular values
of J_eq above ``tol`` times the largest (default ``TOL`` = 1e-6; J_eq as MuJoCo gives
it, rows in metres or radians, unscaled). The tolerance is that of a file's printed
precision: Menagerie files print 6 to 8 significant digits, so two point constraints
written on one revolute axis are dependent only to that precision (the ToddlerBot's,
closed to 3e-8 m, leave relative singular values 2e-8 and 3e-10, next to 1e-2 for the
smallest independent one). The result reports the gap between the smallest singular
value kept and the largest dropped, so that a decision near the tolerance shows.

The equality residuals ``efc_pos`` give a second, independent rank
(:func:`finite_difference_rank`): a central difference along each degree of freedom
(``mj_integratePos``), with the same scaling and tolerance. The tests compare both on
every file (``tests/test_mujoco_oracle.py``).

References: MuJoCo documentation, "Computation: Constraint model" (the ``efc_*`` arrays,
the equality constraint types and their row counts: connect 3, weld 6, joint 1,
tendon 1) and "Programming: MjSpec" (editing a model before compiling it),
https://mujoco.readthedocs.io .
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

TOL = 1e-6
"""Relative singular-value tolerance of the rank (of J_eq as MuJoCo gives it)."""

CLOSE_TOL = 1e-10
"""Closing stops when the largest equality residual is at most this (m or rad)."""

_ROWS = {"connect": 3, "weld": 6, "joint": 1, "tendon": 1}


@dataclass(frozen=True)
class OracleResult:
    """MuJoCo's count at one configuration.

    ``nullity`` = ``columns`` − ``rank``; ``rows`` the equality rows of ``efc_J``;
    ``nu`` MuJoCo's actuator count; ``free_columns`` the dof indices dropped (free
    joints); ``sigma`` the J_eq's singular values (descending); ``gap`` the
    ratio of the smallest kept to the largest dropped (``inf`` when none is dropped);
    ``residual_file`` and ``residual`` the largest |efc_pos| of the equality rows at the
    configuration asked and after closing; ``inactive`` the equalities that are
    inactive at the start (``eq_active0 = 0``: MuJoCo makes no rows for them);
    ``configuration`` ``"qpos0"`` or the keyframe's name.
    """

    nullity: int
    rank: int
    rows: int
    columns: int
    nv: int
    nu: int
    free_columns: tuple[int, ...]
    sigma: tuple[float, ...]
    gap: float
    tolerance: float
    residual_file: float
    residual: float
    inactive: tuple[str, ...]
    equalities: dict[str, int]
    configuration: str


class OracleError(Exception):
    """The oracle cannot handle this model (the reason says why)."""


def spec_without_files(path: str | Path) -> Any:
    """The model's ``MjSpec`` with everything that needs a file besides the XML removed:
    mesh geoms become small spheres (so a body keeps a geom and its mass), and meshes,
    textures with a file, height fields and skins are deleted (materials lose their
    textures)."""
    import mujoco

    spec = mujoco.MjSpec.from_file(str(path))
    for geom in spec.geoms:
        if geom.meshname or geom.type in (mujoco.mjtGeom.mjGEOM_MESH, mujoco.mjtGeom.mjGEOM_SDF):
            geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
            geom.meshname = ""
            geom.size = np.array([0.01, 0.0, 0.0])
        elif geom.type == mujoco.mjtGeom.mjGEOM_HFIELD:
            geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
            geom.hfieldname = ""
            geom.size = np.array([0.01, 0.0, 0.0])
    for material in spec.materials:
        material.textures = [""] * len(material.textures)
    for kind in ("meshes", "textures", "hfields", "skins"):
        for element in list(getattr(spec, kind)):
            spec.delete(element)
    for plugin in list(spec.plugins):
        spec.delete(plugin)
    return spec


def compile_without_files(path: str | Path) -> Any:
    """``spec_without_files(path).compile()``, with a dense constraint Jacobian and
    contacts disabled; an error of MuJoCo's compiler is an :class:`OracleError`."""
    import mujoco

    try:
        model = spec_without_files(path).compile()
    except Exception as exc:  # mujoco raises ValueError or its own error types
        raise OracleError(f"{Path(path).name}: MuJoCo cannot compile it: {exc}") from exc
    model.opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return model


def actuator_moment(model: Any, data: Any) -> np.ndarray:
    """MuJoCo's ``actuator_moment`` (each actuator's row on ``qvel``, after
    ``mj_forward``) as a dense (nu, nv) array."""
    import mujoco

    moment = np.zeros((int(model.nu), int(model.nv)))
    mujoco.mju_sparse2dense(
        moment, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind
    )
    return moment


def dense_jacobian(model: Any, data: Any) -> np.ndarray:
    """``efc_J`` as a dense (nefc, nv) array, from the sparse layout when MuJoCo used it
    (``efc_J_rownnz``, ``efc_J_rowadr``, ``efc_J_colind``)."""
    import mujoco

    nefc, nv = int(data.nefc), int(model.nv)
    if not mujoco.mj_isSparse(model):
        return np.array(data.efc_J[: nefc * nv]).reshape(nefc, nv)
    dense = np.zeros((nefc, nv))
    for i in range(nefc):
        adr, nnz = int(data.efc_J_rowadr[i]), int(data.efc_J_rownnz[i])
        dense[i, data.efc_J_colind[adr : adr + nnz]] = data.efc_J[adr : adr + nnz]
    return dense


def _equality_rows(model: Any, data: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The equality rows' indices into efc, their ``efc_id`` (equality ids) and
    ``efc_pos``."""
    import mujoco

    nefc = int(data.nefc)
    kinds = np.asarray(data.efc_type[:nefc])
    rows = np.flatnonzero(kinds == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY))
    return rows, np.asarray(data.efc_id[rows]), np.array(data.efc_pos[rows])


def _forward(model: Any, data: Any, qpos: np.ndarray) -> None:
    import mujoco

    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)


def free_columns(model: Any) -> list[int]:
    """The dof indices of free joints (six each)."""
    import mujoco

    out: list[int] = []
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            adr = int(model.jnt_dofadr[j])
            out.extend(range(adr, adr + 6))
    return out


def _rank(matrix: np.ndarray, tol: float) -> tuple[int, np.ndarray, float]:
    """Rank of ``matrix``: its singular values above ``tol`` times the largest; with the
    singular values and the gap (smallest kept over largest dropped)."""
    if matrix.size == 0:
        return 0, np.zeros(0), float("inf")
    sigma = np.linalg.svd(matrix, compute_uv=False)
    top = float(sigma[0]) if sigma.size else 0.0
    rank = int(np.sum(sigma > tol * top)) if top > 0 else 0
    if rank == 0 or rank == sigma.size:
        gap = float("inf")
    else:
        gap = float(sigma[rank - 1] / max(sigma[rank], 1e-300))
    return rank, sigma, gap


def _close(model: Any, data: Any, qpos: np.ndarray, keep: list[int]) -> np.ndarray:
    """Gauss–Newton steps ``δv = −J⁺ r`` on the equality residuals (free-joint columns
    held), at most 50, until the largest residual is at most ``CLOSE_TOL``; the
    configuration reached (the start when it does not improve)."""
    import mujoco

    q = qpos.copy()
    best, best_q = np.inf, q.copy()
    for _ in range(50):
        _forward(model, data, q)
        rows, _, pos = _equality_rows(model, data)
        worst = float(np.max(np.abs(pos))) if pos.size else 0.0
        if worst < best:
            best, best_q = worst, q.copy()
        if worst <= CLOSE_TOL:
            break
        J = dense_jacobian(model, data)[rows][:, keep]
        step = np.zeros(model.nv)
        step[keep] = -np.linalg.lstsq(J, pos, rcond=None)[0]
        mujoco.mj_integratePos(model, q, step, 1.0)
    return best_q


def configuration(model: Any, keyframe: str | None) -> np.ndarray:
    """``qpos0``, or the ``qpos`` of the keyframe named ``keyframe``."""
    import mujoco

    if keyframe is None:
        return np.array(model.qpos0)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
    if key < 0:
        raise OracleError(f"no keyframe {keyframe!r}")
    return np.array(model.key_qpos[key])


def equality_jacobian(
    model: Any, qpos: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, Any]:
    """At ``qpos``: the equality rows of the dense ``efc_J`` (all columns), their
    ``efc_id`` and ``efc_pos``, and the ``MjData``."""
    import mujoco

    data = mujoco.MjData(model)
    _forward(model, data, qpos)
    rows, ids, pos = _equality_rows(model, data)
    return dense_jacobian(model, data)[rows], ids, pos, data


def _check_rows(model: Any, ids: np.ndarray) -> tuple[dict[str, int], tuple[str, ...]]:
    """Every active equality has its rows (connect 3, weld 6, joint 1, tendon 1); the
    counts by type and the inactive equalities' names. Other types (flex) are an
    :class:`OracleError`."""
    import mujoco

    counts: dict[str, int] = {}
    inactive = []
    for e in range(model.neq):
        kind = mujoco.mjtEq(model.eq_type[e]).name.removeprefix("mjEQ_").lower()
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_EQUALITY, e) or f"#{e}"
        if kind not in _ROWS:
            raise OracleError(f"equality {name}: type {kind} is not counted by this oracle")
        counts[kind] = counts.get(kind, 0) + 1
        have = int(np.sum(ids == e))
        if not model.eq_active0[e]:
            inactive.append(name)
            want = 0
        else:
            want = _ROWS[kind]
        if have != want:
            raise OracleError(f"equality {name} ({kind}) has {have} rows in efc_J, not {want}")
    return counts, tuple(inactive)


def nullity(
    path: str | Path,
    *,
    keyframe: str | None = None,
    close: bool = True,
    tol: float = TOL,
) -> OracleResult:
    """MuJoCo's nullity of the equality-constraint Jacobian of the model at ``path``
    (module docstring), at ``qpos0`` or ``keyframe``, closed first when ``close``."""
    model = compile_without_files(path)
    q = configuration(model, keyframe)
    free = free_columns(model)
    keep = [i for i in range(model.nv) if i not in set(free)]
    J, ids, pos, data = equality_jacobian(model, q)
    residual_file = float(np.max(np.abs(pos))) if pos.size else 0.0
    if close and pos.size:
        q = _close(model, data, q, keep)
        J, ids, pos, data = equality_jacobian(model, q)
    counts, inactive = _check_rows(model, ids)
    rank, sigma, gap = _rank(J[:, keep], tol)
    return OracleResult(
        nullity=len(keep) - rank,
        rank=rank,
        rows=int(J.shape[0]),
        columns=len(keep),
        nv=int(model.nv),
        nu=int(model.nu),
        free_columns=tuple(free),
        sigma=tuple(float(s) for s in sigma),
        gap=gap,
        tolerance=tol,
        residual_file=residual_file,
        residual=float(np.max(np.abs(pos))) if pos.size else 0.0,
        inactive=inactive,
        equalities=counts,
        configuration=keyframe or "qpos0",
    )


def finite_difference_rank(
    path: str | Path,
    qpos: np.ndarray,
    *,
    step: float = 1e-6,
    tol: float = TOL,
) -> tuple[int, np.ndarray]:
    """The rank of the equality residuals' derivative at ``qpos`` by central differences
    of ``efc_pos`` along each non-free degree of freedom (``mj_integratePos``),
    and thresholded as :func:`nullity`; with the difference matrix (rows × kept dofs).
    Independent of ``efc_J``: it uses the residuals only."""
    import mujoco

    model = compile_without_files(path)
    data = mujoco.MjData(model)
    free = set(free_columns(model))
    keep = [i for i in range(model.nv) if i not in free]
    _forward(model, data, qpos)
    _, ids0, _ = _equality_rows(model, data)
    columns = []
    for i in keep:
        sides = []
        for sign in (1.0, -1.0):
            q = np.array(qpos)
            v = np.zeros(model.nv)
            v[i] = sign * step
            mujoco.mj_integratePos(model, q, v, 1.0)
            _forward(model, data, q)
            _, ids, pos = _equality_rows(model, data)
            if not np.array_equal(ids, ids0):
                raise OracleError("the equality rows change along a finite-difference step")
            sides.append(pos)
        columns.append((sides[0] - sides[1]) / (2 * step))
    D = np.array(columns).T if columns else np.zeros((ids0.size, 0))
    rank, _, _ = _rank(D, tol)
    return rank, D

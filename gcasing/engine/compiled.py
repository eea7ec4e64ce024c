"""The compiled verdict: the kernels of :mod:`gcasing.engine.pose_kernel` (and the
modules it calls) compiled by numba on first use, run over a stack of poses in one
parallel loop (threads; issue #25 item 2).

Nothing here runs at import, and numba itself is imported only by :func:`verdicts`'s
first call (``import gcasing`` and ``gcasing check`` never load a compiler). Each
kernel is compiled from its own code with ``njit(cache=True, nogil=True,
error_model="numpy")`` in a copy of its module's namespace where every kernel it calls
is the compiled one, so the plain modules stay plain Python (the readable reference).
A stack of one and a stack of N run the same per-pose function.

The compiled code is cached on disk in ``$NUMBA_CACHE_DIR/gcasing-<digest>`` (else
``$XDG_CACHE_HOME/gcasing/numba/<digest>``, ``~/.cache`` by default), ``<digest>`` a
hash of the kernel modules' sources: numba keys a cached function by its own file
only, so a change in a kernel it calls would otherwise leave it stale.
"""

from __future__ import annotations

import hashlib
import os
import sys
import threading
import types
from pathlib import Path
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.engine import (
    closure_kernel,
    condition_kernels,
    free_kernels,
    fused_kernel,
    kernels,
    leg_kernels,
    leg_pieces,
    leg_system_kernels,
    line_kernels,
    planar_leg_kernels,
    pose_kernel,
    small_linalg,
    tree_kernels,
)
from gcasing.engine.plan import CodedPlan
from gcasing.engine.tree_plan import CodedClosure, empty_outputs

_MODULES: tuple[types.ModuleType, ...] = (
    small_linalg, kernels, line_kernels, condition_kernels, leg_system_kernels,
    pose_kernel,  # the verdict
    tree_kernels, leg_pieces, planar_leg_kernels, leg_kernels, free_kernels,  # the closure
    closure_kernel,
    fused_kernel,  # closure, verdict and the walk's per-pose checks in one pass
)  # fmt: skip
prange = range  # numba.prange where compiled
verdict_chunk = pose_kernel.verdict_chunk
CHUNK = pose_kernel.CHUNK
closure_block = closure_kernel.closure_block
fused_block = fused_kernel.fused_block
walk_signs = fused_kernel.walk_signs
_LOCK = threading.Lock()
_DRIVER: Any = None
_CLOSURE: Any = None
_FUSED: Any = None
KERNELS: dict[str, Any] = {}
"""Every compiled kernel by its module's and its own name, once compiled (to time or
test one alone)."""


def cache_dir() -> Path:
    """Where the compiled kernels are cached (see the module docstring)."""
    digest = hashlib.sha256()
    for module in _MODULES:
        digest.update(Path(str(module.__file__)).read_bytes())
    tag = digest.hexdigest()[:16]
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given:
        return Path(given) / f"gcasing-{tag}"
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(home) / "gcasing" / "numba" / tag


def _numba() -> Any:
    """numba, its threading layer chosen before its threads start: its own work queue,
    safe in processes forked after it ran (a scan's pool of workers; GNU OpenMP aborts
    there), unless ``NUMBA_THREADING_LAYER`` says otherwise. Calls from several threads
    are serialised (:func:`verdicts`)."""
    import numba

    if not os.environ.get("NUMBA_THREADING_LAYER"):
        settings: Any = numba.config
        settings.THREADING_LAYER = "workqueue"
    return numba


def _announce(where: Path) -> None:
    """One line on stderr before a cold compile (no cache yet for these kernels in
    ``where``: a new installation or a changed kernel), so that a first scan's pause is
    explained."""
    if where.is_dir() and any(where.iterdir()):
        return
    sys.stderr.write(
        "gcasing: compiling the scan engine once (about 2 minutes on 2 cores; cached in "
        f"{where}; GCASING_ENGINE=numpy skips it)\n"
    )
    sys.stderr.flush()


def _compile() -> Any:
    """Compile every kernel function and the parallel driver (lazily: numba compiles
    each on its first call, or loads it from the cache)."""
    where = cache_dir()
    _announce(where)
    numba = _numba()
    from numba.core import config

    jit: Any = numba.njit
    settings: Any = config
    options = {"cache": True, "nogil": True, "error_model": "numpy"}
    functions = {
        id(value): (module, name, value)
        for module in _MODULES
        for name, value in vars(module).items()
        if isinstance(value, types.FunctionType) and value.__module__ == module.__name__
    }
    spaces = {module.__name__: dict(vars(module)) for module in _MODULES}
    compiled: dict[int, Any] = {}
    saved = settings.CACHE_DIR
    settings.CACHE_DIR = str(where)
    try:
        for key, (module, name, f) in functions.items():
            copy = types.FunctionType(
                f.__code__, spaces[module.__name__], name, f.__defaults__, f.__closure__
            )
            copy.__qualname__, copy.__module__ = f.__qualname__, f.__module__
            compiled[key] = jit(**options)(copy)
        KERNELS.update({f"{m.__name__}.{n}": compiled[k] for k, (m, n, _) in functions.items()})
        for space in spaces.values():  # callers see compiled callees
            for name, value in list(space.items()):
                if id(value) in compiled:
                    space[name] = compiled[id(value)]
        space = dict(vars(sys.modules[__name__]))
        space["prange"] = numba.prange
        space["verdict_chunk"] = compiled[id(pose_kernel.verdict_chunk)]
        drive = types.FunctionType(_drive.__code__, space, "_drive")
        drive.__qualname__, drive.__module__ = _drive.__qualname__, __name__
        return jit(parallel=True, **options)(drive)
    finally:
        settings.CACHE_DIR = saved


def _drive(
    screws: FloatArray,
    origin: FloatArray,
    pivots: FloatArray,
    twists: FloatArray,
    tables: Any,
    extra: Any,
    scale: float,
    tol: float,
    th: FloatArray,
    frame: FloatArray,
    out: FloatArray,
    regular: Any,
) -> None:
    """Every pose's verdict, one parallel loop over runs of ``CHUNK`` poses, each with its
    own workspace (run as plain Python, a serial reference of the compiled driver)."""
    n = screws.shape[0]
    for c in prange((n + CHUNK - 1) // CHUNK):
        verdict_chunk(
            c * CHUNK, min(n, (c + 1) * CHUNK), screws, origin, pivots, twists, tables,
            extra, scale, tol, th, frame, out, regular,
        )  # fmt: skip


def set_threads(count: int) -> None:
    """Threads of the compiled verdict's parallel loop (at most numba's pool size)."""
    numba = _numba()
    pool: int = numba.config.NUMBA_NUM_THREADS
    numba.set_num_threads(max(1, min(count, pool)))


def verdicts(
    coded: CodedPlan,
    screws: FloatArray,
    origin: FloatArray,
    pivots: FloatArray,
    twists: FloatArray,
    scale: float,
    tol: float,
) -> tuple[FloatArray, np.ndarray[Any, np.dtype[np.bool_]]]:
    """The verdict columns (N, ``coded.width``) and ``regular`` (N,) of N poses from
    their joint screws (N, R, 6), platform points (N, 3), leg pivots (N, L, 3) and pose
    twists (N, 6, 6) (:func:`gcasing.engine.pose_kernel.pose_verdict`)."""
    global _DRIVER
    n = screws.shape[0]
    out = np.zeros((n, coded.width))
    regular = np.zeros(n, dtype=np.bool_)
    with _LOCK:  # one parallel loop at a time (the work queue runs one)
        if _DRIVER is None:
            _DRIVER = _compile()
        _DRIVER(
            np.ascontiguousarray(screws, dtype=float),
            np.ascontiguousarray(origin, dtype=float),
            np.ascontiguousarray(pivots, dtype=float),
            np.ascontiguousarray(twists, dtype=float),
            coded.tables,
            coded.extra,
            float(scale),
            float(tol),
            coded.thresholds,
            coded.frame,
            out,
            regular,
        )
    return out, regular


def _compile_driver(driver: Any, callees: tuple[types.ModuleType, ...]) -> Any:
    """A parallel driver of this module (:func:`_drive_closure`, :func:`_drive_fused`)
    compiled, the kernels it calls (by name, from the modules ``callees``) compiled as
    :func:`_compile` compiles every kernel (which it runs first, once)."""
    global _DRIVER
    if _DRIVER is None:
        _DRIVER = _compile()
    numba = _numba()
    from numba.core import config

    jit: Any = numba.njit
    settings: Any = config
    space = dict(vars(sys.modules[__name__]))
    space["prange"] = numba.prange
    for module in callees:
        for name in driver.__code__.co_names:
            if f"{module.__name__}.{name}" in KERNELS:
                space[name] = KERNELS[f"{module.__name__}.{name}"]
    drive = types.FunctionType(driver.__code__, space, driver.__name__)
    drive.__qualname__, drive.__module__ = driver.__qualname__, __name__
    saved = settings.CACHE_DIR
    settings.CACHE_DIR = str(cache_dir())
    try:
        return jit(parallel=True, cache=True, nogil=True, error_model="numpy")(drive)
    finally:
        settings.CACHE_DIR = saved


def _drive_closure(
    blocks: Any, given: FloatArray, start: FloatArray, ints: Any, floats: Any, scale: float,
    tol: float, every: bool, q: FloatArray, pose: FloatArray, ok: Any, residual: FloatArray,
    screws: FloatArray, pivots: FloatArray, twists: FloatArray, solutions: FloatArray,
    solutions_ok: FloatArray,
) -> None:  # fmt: skip
    """Every pose's closure, one parallel loop over blocks of poses (``blocks``: their
    bounds), each block's poses in turn on one scratch (run as plain Python, a serial
    reference of the compiled driver)."""
    for b in prange(blocks.shape[0] - 1):
        closure_block(
            blocks[b], blocks[b + 1], given, start, ints, floats, scale, tol, every, q, pose, ok,
            residual, screws, pivots, twists, solutions, solutions_ok,
        )  # fmt: skip


def closures(
    coded: CodedClosure,
    given: FloatArray,
    start: FloatArray,
    tol: float,
    *,
    every: bool = True,
    plain: bool = False,
) -> tuple[FloatArray, ...]:
    """The closure of N poses (:func:`gcasing.engine.closure_kernel.pose_closure`) from
    platform poses ``given`` (N, 6; the task set) and starts (N, nq): q (N, nq), pose
    (N, 6), ok (N,), residual (N,), the stacked screws (N, R, 6), leg pivots (N, L, 3),
    pose twists (N, 6, 6), and each leg's solutions, flat (N, S) and their reality
    (N, F) (unless ``every``, its working mode's only). ``plain``: run the kernels as
    Python (the reference; slow)."""
    global _CLOSURE
    n = given.shape[0]
    outputs = empty_outputs(coded, n)
    pieces = max(1, min(n, 64))
    blocks = np.linspace(0, n, pieces + 1).astype(np.int64)
    arguments: tuple[Any, ...] = (
        blocks,
        np.ascontiguousarray(given, dtype=float),
        np.ascontiguousarray(start, dtype=float),
        coded.ints,
        coded.floats,
        float(coded.scale),
        float(tol),
        bool(every),
        *outputs,
    )
    if plain:
        _drive_closure(*arguments)
        return outputs
    with _LOCK:
        if _CLOSURE is None:
            _CLOSURE = _compile_driver(_drive_closure, (closure_kernel,))
        _CLOSURE(*arguments)
    return outputs


def _drive_fused(
    blocks: Any, walk: Any, given: FloatArray, start: FloatArray, ints: Any, floats: Any,
    closure_scale: float, tables: Any, extra: Any, scale: float, tol: float, th: FloatArray,
    frame: FloatArray, tight: float, n_rows: int, n_legs: int, n_c: int, group_rows: Any,
    group_at: Any, q: FloatArray, pose: FloatArray, ok: Any, residual: FloatArray,
    out: FloatArray, regular: Any, follows: Any, forward: FloatArray, backward: FloatArray,
) -> None:  # fmt: skip
    """A slab's poses in one pass (:func:`gcasing.engine.fused_kernel.fused_block`), one
    parallel loop over blocks of poses, then the signs of each step of its walk
    (:func:`gcasing.engine.fused_kernel.walk_signs`), one parallel loop over blocks of
    positions (run as plain Python, a serial reference of the compiled driver)."""
    for b in prange(blocks.shape[0] - 1):
        fused_block(
            blocks[b], blocks[b + 1], given, start, ints, floats, closure_scale, tables, extra,
            scale, tol, th, frame, tight, n_rows, n_legs, q, pose, ok, residual, out, regular,
            follows,
        )  # fmt: skip
    for b in prange(blocks.shape[0] - 1):
        walk_signs(
            blocks[b], blocks[b + 1], walk, out, pose, n_c, group_rows, group_at, scale,
            forward, backward,
        )  # fmt: skip


def fused(arguments: tuple[Any, ...], threads: int, *, plain: bool = False) -> None:
    """Run :func:`_drive_fused` on ``arguments`` (its parameters, in order) with
    ``threads`` threads, the blocks handed out one at a time (numba's
    ``parallel_chunksize`` 1: a thread that the scan's own thread slows takes fewer);
    ``plain``: as Python (the reference; slow). Releases the GIL while it runs."""
    global _FUSED
    if plain:
        _drive_fused(*arguments)
        return
    with _LOCK:
        if _FUSED is None:
            _FUSED = _compile_driver(_drive_fused, (fused_kernel,))
        numba = _numba()
        set_threads(threads)  # numba's thread count is the calling thread's
        with numba.parallel_chunksize(1):
            _FUSED(*arguments)

"""The ``gcasing`` command line: check, scan, explain, gate, sweep.

This package is thin: each command (a module of its own) parses its options, calls the
library (:mod:`gcasing.engine.outcome`, :mod:`gcasing.engine.loopscan`,
:mod:`gcasing.engine.sweeprun`, ...) and renders the result (:mod:`gcasing.cli.render`
for robot files, :mod:`gcasing.cli.loops` for closed-loop files). Library modules are
imported inside the commands that need them, so that ``gcasing --help`` answers without
loading numpy, Pinocchio or the URDF stack.

Exit codes follow the ruff/mypy convention: 0 when every pose passes, 1 when a
pose is singular, within the margin, unreachable or invalid, 2 on bad input or
usage. Every :class:`~gcasing.errors.GcasingError` becomes one line on stderr
(``--debug`` shows the traceback; :mod:`gcasing.cli.running`).
"""

from __future__ import annotations

import os
from typing import Annotated

import typer

from gcasing.cli.check import check
from gcasing.cli.explain import explain
from gcasing.cli.gate import gate
from gcasing.cli.running import Group
from gcasing.cli.scan import scan
from gcasing.cli.sweep import sweep

# One BLAS thread a process unless the user says otherwise (read when numpy is first
# imported, which the commands do later): gcasing's linear algebra is on stacks of
# tiny matrices, where OpenBLAS's threads bring no speed-up, and with --workers they
# oversubscribe the cores (docs/performance.md, "BLAS threads"). The commands' modules
# imported above import no numpy.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

__all__ = ["app"]

app = typer.Typer(
    name="gcasing",
    cls=Group,
    context_settings={"help_option_names": ["-h", "--help"]},
    help=(
        "Find and explain the singularities of parallel manipulators, lower-mobility "
        "ones included, with the Grassmann-Cayley method of Kanaan, Wenger, Caro and "
        "Chablat. Exit codes: 0 all poses pass, 1 a pose fails, 2 bad input."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

for _command in (check, scan, explain, gate, sweep):
    app.command()(_command)


def _print_version() -> None:
    from importlib.metadata import version as dist_version

    typer.echo(f"gcasing {dist_version('gcasing')}")


@app.command()
def version() -> None:
    """Print the installed gcasing version."""
    _print_version()


def _version_option(value: bool) -> None:
    if value:
        _print_version()
        raise typer.Exit(0)


@app.callback()
def main(
    show_version: Annotated[
        bool,
        typer.Option(
            "--version",
            help="Print the installed gcasing version and exit.",
            callback=_version_option,
            is_eager=True,
        ),
    ] = False,
) -> None:
    """Singularity analysis of parallel manipulators (gcasing)."""

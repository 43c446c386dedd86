"""The output files of a command's result: ``--save FILE.npz``, ``--csv FILE.csv`` and
``--plot FILE.png``.

Each file is written by the result itself (``result.save``, ``result.to_csv``,
:mod:`tyremodal.solver.results_io`) or by the one plotting module
(:func:`tyremodal.explorer.plots.figure`); the paths are checked when the options are parsed (the
folder exists and is writable, the path is not a folder, the extension is right), before any
computation.
"""

from __future__ import annotations

import argparse
import sys

from .argtypes import output_file

__all__ = ["add_output_options", "write_outputs"]


def add_output_options(
    p: argparse.ArgumentParser, *, save: bool = True, csv: bool = True, what: str = "result"
) -> None:
    """Register ``--save FILE.npz`` and / or ``--csv FILE.csv`` on ``p``."""
    if save:
        p.add_argument(
            "--save",
            type=output_file("--save", suffix=".npz"),
            metavar="FILE.npz",
            help=f"write the {what} as NPZ (every field; read back with its class's load)",
        )
    if csv:
        p.add_argument(
            "--csv",
            type=output_file("--csv", suffix=".csv"),
            metavar="FILE.csv",
            help=f"write the {what} as a CSV table (units in the header names)",
        )


def write_outputs(result, args: argparse.Namespace, **plot_options) -> None:
    """Write the files ``args`` asks for: the figure (``--plot``, drawn with
    ``plot_options``), the npz file (``--save``) and the CSV table (``--csv``) of ``result``;
    each written path is named on stderr."""
    path = getattr(args, "plot", None)
    if path:
        from ..plots import figure

        fig = figure(result, **plot_options)
        fig.savefig(path, dpi=fig.dpi)
        print(f"wrote {path}", file=sys.stderr)
    path = getattr(args, "save", None)
    if path:
        result.save(path)
        print(f"wrote {path}", file=sys.stderr)
    path = getattr(args, "csv", None)
    if path:
        result.to_csv(path)
        print(f"wrote {path}", file=sys.stderr)

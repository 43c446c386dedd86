"""``tyremodal export``: our modes and FRFs in other tools' formats (UFF, VTU, XDMF).

The modal basis of a preset (cached on disk, rigid-body modes removed, optionally about a
loaded state) is exported as

* ``--uff55 FILE``: node geometry (dataset 2411) and mode shapes (dataset 55): the real normal
  modes without ``--speed``, the complex modes of the rotating model at ``--speed``;
* ``--vtu-dir DIR``: one VTU file per mode (``mode_001.vtu`` ...) for ParaView;
* ``--xdmf FILE.xdmf``: one period of mode ``--xdmf-mode`` as an XDMF time series;
* ``--frf-uff58 FILE``: the FRF from ``--drive`` to ``--response`` (dataset 58) on the grid
  ``--fmin/--fmax/--df``, of the rotating model at ``--speed`` (default 0).

Every path is checked before anything is computed; ``--json`` prints one summary object.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .argtypes import count, number, output_file, output_folder
from .json_output import print_json

__all__ = ["add_export_command"]

MAX_EXPORT_MODES = 1000
"""At most this many modes are written (one VTU file each)."""


def _frf_request(args):
    """The FRF grid and locations, or None; every inconsistency named before computing."""
    from .rotating import frequency_grid, location_arg

    grid_opts = {o: getattr(args, o, None) for o in ("fmin", "fmax", "df")}
    given = [f"--{o}" for o, v in grid_opts.items() if v is not None]
    if args.frf_uff58 is None:
        extra = given + [o for o, v in (("--drive", args.drive), ("--response", args.response))
                         if v is not None]  # fmt: skip
        if extra:
            raise ValueError(f"{', '.join(extra)} only apply to --frf-uff58 FILE")
        return None
    missing = [f"--{o}" for o, v in grid_opts.items() if v is None]
    missing += [o for o, v in (("--drive", args.drive), ("--response", args.response)) if v is None]
    if missing:
        raise ValueError(f"--frf-uff58 needs {', '.join(missing)}")
    freqs = frequency_grid(args.fmin, args.fmax, args.df)
    if freqs.size < 2:
        raise ValueError(
            f"--df {args.df:g} is out of range (0, {args.fmax - args.fmin:g}] Hz (--fmax - --fmin, "
            "for at least two frequencies)"
        )
    return freqs, location_arg(args.drive, "--drive"), location_arg(args.response, "--response")


def cmd_export(args) -> int:
    from tyremodal.solver.fe.model import fe_mesh
    from tyremodal.solver.interop.uff import write_uff55, write_uff58
    from tyremodal.solver.interop.vtk import complex_mode_frames, write_mode_vtus, write_xdmf_series
    from tyremodal.solver.presets import RingPreset
    from tyremodal.solver.rolling.rotating import rotating_model
    from tyremodal.solver.rolling.speed import rolling_radius_of

    from .rotating import (
        command_basis,
        damping_arg,
        probe_vector,
        resolve_location,
        speed_from_args,
    )

    outputs = [args.uff55, args.vtu_dir, args.xdmf, args.frf_uff58]
    if all(o is None for o in outputs):
        raise ValueError("nothing to export: give --uff55, --vtu-dir, --xdmf and/or --frf-uff58")
    if args.kmh and args.speed is None:
        raise ValueError("--kmh needs --speed")
    request = _frf_request(args)
    if request is not None:
        from .rotating import command_preset

        flat = {"axial", "z"}
        used = {args.direction, args.response_direction or args.direction} & flat
        if used and isinstance(command_preset(args), RingPreset):
            raise ValueError(
                f"--direction/--response-direction {sorted(used)[0]}: the ring model is 2D "
                "(radial, tangential, x or y)"
            )
    if args.xdmf is None and args.xdmf_mode != 1:
        raise ValueError("--xdmf-mode only applies to --xdmf FILE")

    if args.xdmf is not None:
        from .rotating import DEFAULT_MODES, command_preset

        asked = (
            args.modes
            if args.modes is not None
            else DEFAULT_MODES.get(command_preset(args).kind, 40)
        )
        if args.xdmf_mode > asked:
            raise ValueError(f"--xdmf-mode {args.xdmf_mode} is out of range [1, {asked}] (--modes)")
    t_cpu, t_wall = time.process_time(), time.perf_counter()
    preset, basis = command_basis(args)
    if args.xdmf is not None and args.xdmf_mode > basis.nmodes:
        raise ValueError(
            f"--xdmf-mode {args.xdmf_mode} is out of range [1, {basis.nmodes}] (the elastic modes "
            "of the basis)"
        )
    mesh = fe_mesh(preset)
    if mesh.coords.shape != basis.coords.shape or not np.allclose(mesh.coords, basis.coords):
        raise ValueError(f"internal: the mesh of {preset.name} does not match its modal basis")
    speed = None if args.speed is None else speed_from_args(args, rolling_radius_of(basis))
    rot = None
    if speed is not None or request is not None:
        rot = rotating_model(
            basis,
            0.0 if speed is None else speed,
            damping=damping_arg(args.damping),
            extra_stiffness=basis.road_stiffness(),
        )
    if speed is None:  # the real normal modes of the basis
        shapes = basis.shapes
        omega = basis.omega
        eigenvalues = None
        kind = "real"
    else:
        cm = rot.modes()
        shapes = cm.physical(basis)
        omega = cm.eigenvalues.imag
        eigenvalues = cm.eigenvalues
        kind = "complex"
    freqs_hz = omega / (2 * np.pi)
    written: dict = {}
    label = f"tyre-modal {preset.name}" + ("" if speed is None else f" at {speed:.6g} rad/s")
    if args.uff55 is not None:
        write_uff55(
            args.uff55,
            coords=basis.coords,
            shapes=shapes,
            frequencies_hz=None if eigenvalues is not None else freqs_hz,
            eigenvalues=eigenvalues,
            damping_ratio=None if eigenvalues is not None else np.full(omega.size, args.damping),
            description=label,
        )
        written["uff55"] = args.uff55
    if args.vtu_dir is not None:
        Path(args.vtu_dir).mkdir(exist_ok=True)
        paths = write_mode_vtus(args.vtu_dir, mesh=mesh, shapes=shapes, frequencies_hz=freqs_hz)
        written["vtu"] = [str(p) for p in paths]
    if args.xdmf is not None:
        k = args.xdmf_mode - 1
        times, frames = complex_mode_frames(shapes[:, k], float(omega[k]), frames=args.frames)
        write_xdmf_series(args.xdmf, mesh=mesh, times=times, displacements=frames)
        written["xdmf"] = args.xdmf
    frf_info = None
    if request is not None:
        from tyremodal.solver.rolling.frf import frf

        grid, drive_loc, resp_loc = request
        drive = resolve_location(basis, drive_loc, "--drive")
        response = resolve_location(basis, resp_loc, "--response")
        rdir = args.response_direction or args.direction
        f_in = probe_vector(basis, drive["node"], args.direction, "--direction")
        f_out = probe_vector(basis, response["node"], rdir, "--response-direction")
        res = frf(rot, 2 * np.pi * grid, outputs=f_out, inputs=f_in, kind=args.kind)
        write_uff58(
            args.frf_uff58,
            frequencies_hz=grid,
            frf=res.frf[:, 0, :],
            response_nodes=[response["node"]],
            response_directions=[rdir],
            reference_node=drive["node"],
            reference_direction=args.direction,
            coords=basis.coords,
            kind=args.kind,
            description=label,
        )
        written["uff58"] = args.frf_uff58
        frf_info = {
            "kind": args.kind,
            "frequencies": int(grid.size),
            "fmin_hz": float(grid[0]),
            "fmax_hz": float(grid[-1]),
            "drive": {**drive, "direction": args.direction},
            "response": {**response, "direction": rdir},
        }
    summary = {
        "model": preset.name,
        "modes": int(basis.nmodes),
        "shapes": kind,
        "speed_rad_s": speed,
        "load_n": float(basis.load),
        "deflection_m": float(basis.deflection),
        "frequencies_hz": [float(f) for f in freqs_hz],
        "written": written,
        "frf": frf_info,
        "cpu_seconds": time.process_time() - t_cpu,
        "wall_seconds": time.perf_counter() - t_wall,
    }
    for what, where in written.items():
        text = f"{len(where)} files in {args.vtu_dir}" if what == "vtu" else where
        print(f"wrote {what}: {text}", file=sys.stderr)
    if args.json:
        print_json(summary)
        return 0
    state = f", load {basis.load:.1f} N" if basis.load else ""
    spd = "" if speed is None else f", Ω = {speed:.4g} rad/s"
    print(f"model {preset.name}: {basis.nmodes} elastic {kind} modes{state}{spd}")
    for what, where in written.items():
        print(f"  {what:6} {f'{len(where)} files in {args.vtu_dir}' if what == 'vtu' else where}")
    return 0


def add_export_command(sub) -> None:
    """Register ``tyremodal export``."""
    from .rotating import add_common_options, hz_text

    p = sub.add_parser(
        "export",
        help="write modes (UFF 55, VTU, XDMF) and FRFs (UFF 58) for other tools",
        description="Export the modal basis: real normal modes, or with --speed the complex "
        "modes of the rolling tyre; an FRF (--frf-uff58) of the rotating model at --speed "
        "(default 0). Locations: angles in degrees about the axle (contact patch at -90) or "
        "node:N. UFF node numbers are our node index + 1; units SI.",
    )
    add_common_options(p, damping_default=0.02)
    p.add_argument(
        "--speed",
        type=number("--speed"),
        default=None,
        help="Ω in rad/s (or --kmh): export the complex modes at this speed",
    )
    p.add_argument("--kmh", action="store_true", help="--speed is a vehicle speed in km/h")
    p.add_argument("--uff55", type=output_file("--uff55"), metavar="FILE", help="UFF 2411 + 55")
    p.add_argument(
        "--vtu-dir", type=output_folder("--vtu-dir"), metavar="DIR", help="one VTU per mode"
    )
    p.add_argument(
        "--xdmf",
        type=output_file("--xdmf", suffix=".xdmf"),
        metavar="FILE.xdmf",
        help="one period of a mode as an XDMF time series",
    )
    p.add_argument(
        "--xdmf-mode",
        type=count("--xdmf-mode", high=MAX_EXPORT_MODES),
        default=1,
        metavar="K",
        help="the mode (1 = lowest elastic) animated by --xdmf (default 1)",
    )
    p.add_argument(
        "--frames",
        type=count("--frames", low=2, high=360),
        default=24,
        help="frames per period for --xdmf (default 24)",
    )
    p.add_argument("--frf-uff58", type=output_file("--frf-uff58"), metavar="FILE", help="UFF 58")
    p.add_argument("--drive", default=None, metavar="ANGLE_DEG|node:N", help="FRF force location")
    p.add_argument("--response", default=None, metavar="ANGLE_DEG|node:N", help="FRF response")
    dirs = ("radial", "tangential", "axial", "x", "y", "z")
    p.add_argument("--direction", choices=dirs, default="radial", help="FRF force direction")
    p.add_argument(
        "--response-direction",
        choices=dirs,
        default=None,
        help="FRF response direction (default: the force direction)",
    )
    p.add_argument(
        "--kind",
        choices=("receptance", "mobility", "accelerance"),
        default="receptance",
        help="FRF: displacement, velocity or acceleration per force (default receptance)",
    )
    # no defaults: cli_checks validates the grid only where all three are given
    p.add_argument("--fmin", type=hz_text("--fmin"), default=argparse.SUPPRESS, help="FRF, Hz")
    p.add_argument("--fmax", type=hz_text("--fmax"), default=argparse.SUPPRESS, help="FRF, Hz")
    p.add_argument("--df", type=hz_text("--df"), default=argparse.SUPPRESS, help="FRF step, Hz")
    p.add_argument("--json", action="store_true", help="one JSON summary object on stdout")
    p.set_defaults(func=cmd_export)

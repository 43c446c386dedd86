"""``tyremodal explore``: the explorer's web GUI (viser) on a preset, until Ctrl-C."""

from __future__ import annotations

import argparse
import sys
import time


def cmd_explore(args) -> int:
    from .app import ExplorerApp, check_model

    check_model(args.model)  # a bad model ends here with the CLI's one-line error
    app = ExplorerApp(
        args.model,
        host=args.host,
        port=args.port,
        light=args.light,
        rerun=args.rerun,
        n_modes=args.modes,
        fps=args.fps,
    )
    print(f"tyre-modal explorer on {args.model}: {app.url}  (Ctrl-C to stop)", flush=True)
    if app.rerun_message:
        print(app.rerun_message, flush=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        print("stopping", file=sys.stderr)
    finally:
        app.stop()
    return 0


def _fps(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--fps must be a number, got {text!r}") from None
    if not 1 <= v <= 120:
        raise argparse.ArgumentTypeError("--fps must be in [1, 120]")
    return v


def add_explore_command(sub) -> None:
    """Register ``explore``."""
    from .cli_common import positive_int

    p = sub.add_parser("explore", help="web GUI: the rolling, loaded tyre's modes, live")
    p.add_argument(
        "model",
        nargs="?",
        default="tyre-ring",
        help="preset name or path to a .toml preset (default tyre-ring)",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    p.add_argument(
        "--rerun",
        choices=("off", "spawn", "serve"),
        default="off",
        help="stream the animation to rerun: spawn a native viewer, or serve its web viewer "
        "(gRPC on port 9876, web on 9090; both listen on --host only, default 127.0.0.1)",
    )
    p.add_argument("--light", action="store_true", help="light rendering: no shadows, no env map")
    p.add_argument(
        "--modes",
        type=positive_int("--modes"),
        default=40,
        help="initial number of modes (default 40)",
    )
    p.add_argument("--fps", type=_fps, default=30.0, help="animation frame rate (default 30)")
    p.set_defaults(func=cmd_explore)

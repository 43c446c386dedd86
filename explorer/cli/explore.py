"""``tyremodal explore``: the explorer's web GUI (viser) on a preset, until Ctrl-C."""

from __future__ import annotations

import argparse
import ipaddress
import socket
import sys
import time
from pathlib import Path


def cmd_explore(args) -> int:
    from ..gui.app import ExplorerApp, check_model

    # bad input ends here, before anything is served, with the CLI's one-line error (status 2)
    args.host = check_host(args.host)
    args.port = check_port(args.port)
    if args.user_dir is not None and not Path(args.user_dir).is_dir():
        raise ValueError(f"--user-dir {args.user_dir!r} is not a directory")
    check_model(args.model, user_dir=args.user_dir)
    scene = None
    if args.scene is not None:
        from ..gui.scenes import get_scene

        scene = get_scene(args.scene)  # an unknown name: one line listing the choices
    app = ExplorerApp(
        args.model,
        host=args.host,
        port=args.port,
        light=args.light,
        rerun=args.rerun,
        n_modes=args.modes,
        fps=args.fps,
        user_dir=args.user_dir,
    )
    if scene is not None:
        app.load_scene(scene.name)
    what = f"scene {scene.name} ({scene.model})" if scene is not None else args.model
    print(f"tyre-modal explorer on {what}: {app.url}  (Ctrl-C to stop)", flush=True)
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


def check_port(text) -> int:
    """--port: an integer in 1..65535, or 0 (any free port); ValueError otherwise."""
    try:
        v = int(str(text).strip())
    except ValueError:
        raise ValueError(f"--port must be an integer in 1..65535 (or 0), got {text!r}") from None
    if not 0 <= v <= 65535:
        raise ValueError(f"--port = {v} must be in 1..65535 (or 0: any free port)")
    return v


def check_host(text: str) -> str:
    """--host: an IPv4/IPv6 address, or a name that resolves; ValueError otherwise."""
    try:
        ipaddress.ip_address(text)
        return text
    except ValueError:
        pass
    parts = text.split(".")
    if not text or all(p.isdigit() for p in parts) or ":" in text:
        # dotted numbers or colons that are not an address (256.1.1.1): never sent to DNS
        raise ValueError(f"--host {text!r} is not a valid IP address")
    try:
        socket.getaddrinfo(text, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as exc:
        raise ValueError(
            f"--host {text!r} is neither an IP address nor a resolvable name ({exc})"
        ) from None
    return text


def add_explore_command(sub) -> None:
    """Register ``explore``."""
    from .common import positive_int

    p = sub.add_parser("explore", help="web GUI: the rolling, loaded tyre's modes, live")
    p.add_argument(
        "model",
        nargs="?",
        default="tyre-ring",
        help="a shipped preset (default tyre-ring), a .toml file, or 'dir: NAME' for a .toml "
        "of --user-dir",
    )
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to serve on: an IP address or a resolvable name (default 127.0.0.1)",
    )
    p.add_argument("--port", default=8080, help="port 1..65535, 0 = any free port (default 8080)")
    p.add_argument(
        "--user-dir",
        default=None,
        metavar="DIR",
        help="a directory whose .toml presets and .csv roads clients may choose by name "
        "(files strictly inside DIR; clients never name a server path)",
    )
    p.add_argument(
        "--rerun",
        choices=("off", "spawn", "serve"),
        default="off",
        help="stream the animation to rerun: spawn a native viewer, or serve its web viewer "
        "(gRPC on port 9876, web on 9090; both listen on --host only, default 127.0.0.1)",
    )
    from ..gui.scenes import scene_names

    p.add_argument(
        "--scene",
        default=None,
        metavar="NAME",
        help="start on a ready-made demo (model, operating point, mode, camera, text): "
        + ", ".join(scene_names()),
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

"""``onewheel render``: a picture of the rig (MuJoCo's offscreen renderer on the MJCF) and,
with ``--video``, a run replayed from its record as GIF or MP4."""

from __future__ import annotations

from pathlib import Path

from onewheel_mj.cli.args import (
    add_excitation_options,
    add_run_options,
    key_values,
    params_from,
    spec_from_args,
    writable_file,
)
from onewheel_mj.params import ParameterError


def add_subcommand(sub) -> None:
    from onewheel_mj.drawing import DISPLAY_SCALE
    from onewheel_mj.report.render import CAMERAS, DEFAULT_CAMERA, DEFAULT_SIZE

    p = sub.add_parser(
        "render", help="a picture of the rig (PNG) and a replayed run (GIF or MP4)",
        description="Render the rig with MuJoCo's offscreen renderer (MUJOCO_GL=egl needs no "
                    "display). --out writes a still of the rig during the run (or at rest "
                    "with --at-rest); --video replays the run from its record, displacements "
                    "times --scale.")
    p.add_argument("--out", metavar="RIG.png", help="write a still image (PNG)")
    p.add_argument("--video", metavar="RUN.gif|RUN.mp4", help="write the run as a video")
    p.add_argument("--at-rest", action="store_true", help="the still shows the rig at rest")
    p.add_argument("--scale", type=float, default=DISPLAY_SCALE,
                   help=f"factor on the displacements in the pictures (default: "
                        f"{DISPLAY_SCALE:g}; 1 is true scale, millimetres on a 1 m rig)")
    p.add_argument("--camera", default=DEFAULT_CAMERA, choices=CAMERAS,
                   help=f"camera: oblique (framing the rig) or the MJCF's front and side "
                        f"(default: {DEFAULT_CAMERA})")
    p.add_argument("--width", type=int, default=DEFAULT_SIZE[0], help="pixels (max 1280)")
    p.add_argument("--height", type=int, default=DEFAULT_SIZE[1], help="pixels (max 720)")
    p.add_argument("--fps", type=float, default=25.0, help="video frames per second "
                   "(default: 25, real time)")
    first_run_option = len(p._actions)
    p.add_argument("--method", default="A", help="controller of the run (default: A)")
    p.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="controller option (repeatable)")
    p.add_argument("--set", action="append", metavar="PARAM=VALUE",
                   help="override a rig parameter (repeatable)")
    add_excitation_options(p)
    add_run_options(p)
    for action in p._actions:
        if action.dest == "duration":
            action.default = 4.0
            action.help = "recorded time [s] (default here: 4)"
    # the options only a run uses (not --set: the still at rest shows the rig it sets)
    run_only = {a.dest: a.option_strings[0] for a in p._actions[first_run_option:]
                if a.option_strings and a.dest != "set"}
    p.set_defaults(func=cmd_render, offscreen_gl=True,  # main() sets MUJOCO_GL=egl
                   run_only=run_only)


def _check_used(args) -> None:
    """An option the picture would ignore is an error: ``--fps`` without ``--video``; with
    ``--at-rest`` and no ``--video`` nothing runs, so the run's options and ``--scale``
    (the displacements shown) have nothing to act on."""
    given = getattr(args, "given", None)
    if given is None:  # a namespace built in code: nothing to tell typed from defaults
        return
    if "fps" in given and not args.video:
        raise ParameterError("--fps applies to the video (--video)")
    if args.at_rest and not args.video:
        unused = [flag for dest, flag in getattr(args, "run_only", {}).items()
                  if dest in given] + (["--scale"] if "scale" in given else [])
        if unused:
            raise ParameterError(f"{unused[0]} applies to a run, and --at-rest without "
                                 f"--video runs none")


def cmd_render(args) -> int:
    from onewheel_mj.report import render

    if not (args.out or args.video):
        raise ParameterError("render needs --out RIG.png, --video RUN.gif|mp4 or both")
    if args.out and Path(args.out).suffix.lower() != ".png":
        raise ParameterError(f"--out {args.out!r}: the name must end in .png")
    if args.at_rest and not args.out:
        raise ParameterError("--at-rest applies to the still (--out)")
    _check_used(args)
    if not args.scale > 0:
        raise ParameterError(f"--scale must be > 0, got {args.scale}")
    if not 1 <= args.fps <= 100:
        raise ParameterError(f"--fps must be in 1..100, got {args.fps}")
    render.check_size(args.width, args.height)
    for path, what in ((args.out, "--out"), (args.video, "--video")):
        if path:
            writable_file(path, what)
    if args.video:
        if Path(args.video).suffix.lower() not in render.VIDEO_SUFFIXES:
            raise ParameterError(f"--video {args.video!r}: the name must end in .gif or .mp4")
        why = render.video_available(Path(args.video).suffix)
        if why:
            raise ParameterError(why)
    spec = spec_from_args(args, options=key_values(args.option, "--option"))
    params = params_from(args)
    series = None
    if args.video or not args.at_rest:
        from onewheel_mj.runner import run

        result = run(spec)
        if result.diverged:
            raise ParameterError(f"the run diverged: {result.diverged}")
        series = result.series
    renderer = render.RigRenderer(params, args.camera, (args.width, args.height))
    try:
        if args.out:
            if series is None:
                frame = renderer.frame()
            else:  # the moment of the largest suspension deflection: the motion is seen
                import numpy as np

                k = int(np.nanargmax(np.abs(series["susp_defl"])))
                frame = renderer.frame({key: series[key][k] for key in render.JOINTS.values()},
                                       args.scale)
            render.write_png(args.out, frame)
            print(f"rig picture written to {args.out}")
        if args.video:
            _, n = render.write_video(args.video, renderer.replay(series, args.scale, args.fps),
                                      args.fps)
            print(f"{n} frames ({n / args.fps:.1f} s) written to {args.video}")
    finally:
        renderer.close()
    return 0

#!/usr/bin/env python3
"""Render a signing run of the simulated robot to MP4 / GIF (headless, offscreen).

The motion is retargeted to the robot (robostar_retarget), executed by the torque-PD simulator
(robostar_sim.G1Sim) and the executed configurations are rendered from a fixed front camera
(or a named scene camera); `--skeleton` adds the human SMPL-X skeleton on the left.

Motion sources (one of):
    --synth-index I   sentence I of the embedded SynthSign test split (default 0)
    --motion FILE     an .npz with `data` (T, 133) [rad] and `fps`

Examples:
    .venv/bin/python scripts/render_run.py --out runs/sim.mp4 --skeleton
    .venv/bin/python scripts/render_run.py --motion clip.npz --out clip.gif --reference
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")  # before mujoco is imported anywhere


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    src = parser.add_mutually_exclusive_group()
    src.add_argument("--synth-index", type=int, default=0, help="SynthSign test sentence")
    src.add_argument("--motion", type=Path, help=".npz with data (T, 133) and fps")
    parser.add_argument("--out", type=Path, required=True, help="output .mp4 or .gif")
    parser.add_argument("--model", default=None, help="robot scene MJCF (default: project)")
    parser.add_argument(
        "--camera", default="", help="scene camera name (default: a fixed upper-body front view)"
    )
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--max-frames", type=int, default=None, help="render at most N frames")
    parser.add_argument(
        "--no-meshes", action="store_true", help="draw primitives, not the public G1's meshes"
    )
    parser.add_argument("--skeleton", action="store_true", help="human skeleton side by side")
    parser.add_argument(
        "--reference", action="store_true", help="render the reference, not the simulation"
    )
    args = parser.parse_args(argv)
    if args.out.suffix not in (".mp4", ".gif"):
        parser.error(f"--out must end in .mp4 or .gif, got {args.out}")

    import numpy as np
    from tqdm import tqdm

    from robostar_core.motion.fk import BuiltinSkeleton
    from robostar_retarget.retargeter import Retargeter
    from robostar_sim.model import build_sim_model, default_model_path
    from robostar_sim.render import render_model, render_trajectory, skeleton_panel
    from robostar_sim.sim import G1Sim

    if args.motion is not None:
        with np.load(args.motion) as z:
            data, fps = np.asarray(z["data"], dtype=np.float32), float(z["fps"])
        text = args.motion.stem
    else:
        from robostar_data.synth import SynthSign

        motion = SynthSign(seed=0).split("test")[args.synth_index]
        data, fps, text = motion.data, motion.fps, motion.text
    if args.max_frames:
        data = data[: args.max_frames]
    print(f"motion: {text!r}, {data.shape[0]} frames at {fps} fps", flush=True)

    trajectory = Retargeter().retarget(data, fps=fps)
    sim_model = build_sim_model(args.model or default_model_path())
    if args.reference:
        q = trajectory.positions
    else:
        result = G1Sim(sim_model).track(
            trajectory.names, trajectory.positions, trajectory.fps, trajectory.velocities
        )
        q = result.executed
        err = np.degrees(np.abs(result.executed - result.reference)).mean()
        print(f"simulated: joint MAE {err:.2f} deg", flush=True)
    human = None
    if args.skeleton:
        skel = BuiltinSkeleton()
        fk = skel.forward(data)
        human = skeleton_panel(
            fk.positions, skel.parents, width=args.height, height=args.height, title=text
        )
    bar = tqdm(total=q.shape[0], desc="render", unit="frame")
    out = render_trajectory(
        render_model(args.model, meshes=False if args.no_meshes else None),
        trajectory.names,
        q,
        fps,
        args.out,
        camera=args.camera,
        width=args.width,
        height=args.height,
        human=human,
        progress=bar.update,
    )
    bar.close()
    print(f"wrote {out}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

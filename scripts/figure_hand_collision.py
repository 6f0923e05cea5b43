#!/usr/bin/env python3
"""Draw the robot's right hand where its fingers went through each other, and now.

For SynthSign test sentences, streamed through the retargeter as the retarget node runs it, the
frames with the deepest interpenetration between the phalanges of the right hand when
self-collision avoidance is off (``HandRetargetConfig(collision_weight=0)``) are rendered
above the same frames with the default retargeter (collision capsules drawn, depth from
MuJoCo's own collision in the titles).

    .venv/bin/python scripts/figure_hand_collision.py --out docs/images/hand_self_collision.png
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")  # headless, before mujoco is imported anywhere


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=Path("docs/images/hand_self_collision.png"))
    p.add_argument("--sentences", type=int, default=12, help="SynthSign test sentences searched")
    p.add_argument("--frames", type=int, default=5, help="frames drawn")
    return p.parse_args()


def _depth(model, data, q_adr, q) -> float:
    """Deepest contact [m] between two bodies of the right hand (0 when none)."""
    import mujoco

    data.qpos[q_adr] = q
    mujoco.mj_forward(model, data)
    worst = 0.0
    for c in data.contact[: data.ncon]:
        a = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[c.geom1])
        b = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[c.geom2])
        if a.startswith("right_") and b.startswith("right_") and "finger" in a + b:
            worst = min(worst, c.dist)
    return worst


def main() -> int:
    args = _parse()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import mujoco
    import numpy as np

    from robostar_core.robot import EMBEDDED_SCENE
    from robostar_data.synth.corpus import SynthSign
    from robostar_retarget import HandRetargetConfig, RetargetConfig, Retargeter

    motions = SynthSign(seed=0).split("test")[: args.sentences]
    solvers = {
        "without self-collision avoidance": Retargeter(
            config=RetargetConfig(hand=HandRetargetConfig(collision_weight=0.0))
        ),
        "with it (default)": Retargeter(),
    }
    model = mujoco.MjModel.from_xml_path(str(EMBEDDED_SCENE))
    data = mujoco.MjData(model)
    names = next(iter(solvers.values())).spec.joint_names
    q_adr = [model.joint(n).qposadr[0] for n in names]
    poses = {}
    for label, rt in solvers.items():
        seq = []
        for m in motions:
            rt.reset()
            seq.append(np.stack([r.positions for r in rt.retarget_frames(m.data, fps=m.fps)]))
        poses[label] = np.concatenate(seq)
    before = next(iter(poses.values()))
    depth_before = np.array([_depth(model, data, q_adr, q) for q in before])
    # the deepest frames, at least 12 frames (0.5 s) apart
    picked: list[int] = []
    for t in np.argsort(depth_before):
        if all(abs(int(t) - p) >= 12 for p in picked):
            picked.append(int(t))
        if len(picked) == args.frames:
            break
    renderer = mujoco.Renderer(model, height=300, width=300)
    opt = mujoco.MjvOption()
    opt.geomgroup[:] = 0
    opt.geomgroup[3] = 1  # the collision capsules and boxes
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.azimuth, cam.elevation = 0.22, 200.0, -20.0
    fig, axes = plt.subplots(2, len(picked), figsize=(2.4 * len(picked), 5.8), squeeze=False)
    for row, (label, q_all) in enumerate(poses.items()):
        for k, t in enumerate(picked):
            d = _depth(model, data, q_adr, q_all[t])
            cam.lookat[:] = data.body("right_finger3_link2").xpos
            renderer.update_scene(data, camera=cam, scene_option=opt)
            ax = axes[row, k]
            ax.imshow(renderer.render())
            ax.axis("off")
            ax.set_title(f"deepest {-1000 * d:.0f} mm" if d < 0 else "no contact", fontsize=9)
        fig.text(0.005, 0.75 - 0.48 * row, label, rotation=90, fontsize=9, va="center")
    renderer.close()
    fig.suptitle("right hand, SynthSign test frames with the deepest finger overlap", fontsize=10)
    fig.tight_layout(rect=(0.02, 0, 1, 0.96), h_pad=1.5)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=100)
    plt.close(fig)
    share = [float((np.array([_depth(model, data, q_adr, q) for q in p]) < -1e-3).mean())
             for p in poses.values()]  # fmt: skip
    print(f"{args.out}: frames with right-hand fingers > 1 mm inside each other: "
          f"{share[0]:.1%} without, {share[1]:.1%} with")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())

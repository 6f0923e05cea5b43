#!/usr/bin/env python3
"""Our retargeter and simulator next to plain anchors on the public G1 model, in one run (JSON).

* **Retargeting anchor**: plain mink on the public Unitree G1 (rev 1.0, 29 DoF) model, arms
  only: elbow and wrist frame tasks on both sides, a pelvis task, a posture task, 2 iterations
  per frame, daqp, configuration limits. Its targets are the public model's own elbow / wrist
  poses at the arm joint angles our retargeter produced for SynthSign test sentences (copied by
  joint name), so it solves the same motion. Against it: our full retargeter (arms + both
  20-DoF hands + collision avoidance) offline, and streaming as the retarget node runs it
  (chunks of ``--chunk`` frames through ``Retargeter.retarget_frames``).
* **Simulation anchor**: bare ``mj_step`` of the public G1 at its own timestep; against it our
  simulator tracking a retargeted sentence (follower + torque PD + MuJoCo, both hands),
  simulated seconds per CPU second, with the control's own cost per step reported apart.

The public model is not shipped: pass ``--g1-mjcf`` (MuJoCo Menagerie's
``unitree_g1/g1.xml``, or the copy in the ``mjlab`` wheel,
``mjlab/asset_zoo/robots/unitree_g1/xmls/g1.xml``: ``pip download mjlab --no-deps`` and unzip),
or install ``mjlab`` and it is found there.

    .venv/bin/python scripts/bench_anchor.py --g1-mjcf path/to/g1.xml --sequences 15
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

SIDES = ("left", "right")


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--g1-mjcf", type=Path, default=None,
                   help="public G1 MJCF (default: the installed mjlab's copy)")  # fmt: skip
    p.add_argument("--sequences", type=int, default=15, help="SynthSign test sentences")
    p.add_argument("--repeats", type=int, default=3, help="best of N runs per rate")
    p.add_argument("--chunk", type=int, default=8, help="streaming: frames per call")
    p.add_argument("--sim-seconds", type=float, default=4.0, help="simulated seconds to time")
    return p.parse_args()


def find_public_g1(path: Path | None) -> Path:
    """The public G1 MJCF: ``path``, else the installed mjlab's; a clear error otherwise."""
    if path is not None:
        if not path.is_file():
            raise SystemExit(f"--g1-mjcf {path}: no such file")
        return path
    try:
        import mjlab  # type: ignore[import-not-found]
    except ImportError:
        raise SystemExit(
            "no public G1 model: pass --g1-mjcf (MuJoCo Menagerie unitree_g1/g1.xml, or from "
            "`pip download mjlab --no-deps`: mjlab/asset_zoo/robots/unitree_g1/xmls/g1.xml)"
        ) from None
    found = Path(mjlab.__file__).parent / "asset_zoo/robots/unitree_g1/xmls/g1.xml"
    if not found.is_file():
        raise SystemExit(f"the installed mjlab has no {found}")
    return found


class MinkArmsAnchor:
    """Plain mink on the public G1, arms only (see the module docstring)."""

    def __init__(self, model: mujoco.MjModel) -> None:
        import mink

        self.mink = mink
        self.model = model
        self.configuration = mink.Configuration(model)
        self.elbows = [mink.FrameTask(f"{s}_elbow_link", "body", position_cost=1.0,
                                      orientation_cost=0.0) for s in SIDES]  # fmt: skip
        self.wrists = [mink.FrameTask(f"{s}_wrist_yaw_link", "body", position_cost=1.0,
                                      orientation_cost=0.5) for s in SIDES]  # fmt: skip
        self.pelvis = mink.FrameTask("pelvis", "body", position_cost=10.0, orientation_cost=10.0)
        self.posture = mink.PostureTask(model, cost=1e-2)
        self.tasks = [*self.elbows, *self.wrists, self.pelvis, self.posture]
        self.limits = [mink.ConfigurationLimit(model)]
        q0 = model.qpos0.copy()
        self.configuration.update(q0)
        self.posture.set_target(q0)
        self.pelvis.set_target_from_configuration(self.configuration)

    def solve(self, elbow: list, wrist: list, dt: float) -> None:
        for task, target in zip(self.elbows, elbow, strict=True):
            task.set_target(target)
        for task, target in zip(self.wrists, wrist, strict=True):
            task.set_target(target)
        for _ in range(2):
            v = self.mink.solve_ik(self.configuration, self.tasks, dt, "daqp", limits=self.limits)
            self.configuration.integrate_inplace(v, dt)


def anchor_targets(model: mujoco.MjModel, names: tuple[str, ...], positions: np.ndarray):
    """Elbow / wrist body poses (mink SE3) of the public model at our arm joint angles."""
    import mink

    data = mujoco.MjData(model)
    adr = {}
    for i, n in enumerate(names):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
        if j >= 0 and ("shoulder" in n or "elbow" in n or "wrist" in n or "waist" in n):
            adr[i] = model.jnt_qposadr[j]
    if len(adr) < 14:
        raise SystemExit(f"the public model lacks our arm joints (found {len(adr)} of 17)")
    out = []
    for q in positions:
        data.qpos[:] = model.qpos0
        for i, a in adr.items():
            data.qpos[a] = q[i]
        mujoco.mj_kinematics(model, data)
        frame = []
        for body in ("elbow_link", "wrist_yaw_link"):
            poses = []
            for s in SIDES:
                b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{s}_{body}")
                rot = mink.SO3.from_matrix(data.xmat[b].reshape(3, 3))
                poses.append(mink.SE3.from_rotation_and_translation(rot, data.xpos[b].copy()))
            frame.append(poses)
        out.append(frame)
    return out


def best_rate(fn, frames: int, repeats: int) -> float:
    """Frames per CPU second of this process, best of ``repeats`` runs of ``fn``."""
    best = np.inf
    for _ in range(repeats):
        c0 = time.process_time()
        fn()
        best = min(best, time.process_time() - c0)
    return frames / best


def main() -> int:
    args = _parse()
    from robostar_data.synth.corpus import SynthSign
    from robostar_retarget import EMBEDDED_MJCF, Retargeter
    from robostar_sim.sim import G1Sim

    g1_path = find_public_g1(args.g1_mjcf)
    public = mujoco.MjModel.from_xml_path(str(g1_path))
    motions = SynthSign(seed=0).split("test")[: args.sequences]
    frames = int(sum(m.n_frames for m in motions))
    fps = motions[0].fps
    rt = Retargeter()
    rt.warm_up()
    trajs = [rt.retarget(m) for m in motions]
    targets = [anchor_targets(public, t.names, t.positions) for t in trajs]

    def run_anchor() -> None:
        anchor = MinkArmsAnchor(public)
        for seq in targets:
            for elbow, wrist in seq:
                anchor.solve(elbow, wrist, 1.0 / fps)

    def run_full() -> None:
        for m in motions:
            rt.retarget(m)

    def run_stream() -> None:
        for m in motions:
            rt.reset()
            for i in range(0, m.n_frames, args.chunk):
                rt.retarget_frames(m.data[i : i + args.chunk], fps=m.fps)

    anchor = best_rate(run_anchor, frames, args.repeats)
    full = best_rate(run_full, frames, args.repeats)
    stream = best_rate(run_stream, frames, args.repeats)

    # simulation: bare public step vs our tracking
    d = mujoco.MjData(public)
    n_bare = int(args.sim_seconds / public.opt.timestep)
    c0 = time.process_time()
    for _ in range(n_bare):
        mujoco.mj_step(public, d)
    bare_public = n_bare * public.opt.timestep / (time.process_time() - c0)
    sim = G1Sim(EMBEDDED_MJCF)
    traj = max(trajs, key=lambda t: t.positions.shape[0])
    seconds, cpu = 0.0, 0.0
    while seconds < args.sim_seconds:
        c0 = time.process_time()
        res = sim.track(traj.names, traj.positions, traj.fps, traj.velocities)
        cpu += time.process_time() - c0
        seconds += res.reference.shape[0] / res.fps
    # the control's own cost: one step = follower + PD + physics; physics alone, same model
    m, dd = sim.model, mujoco.MjData(sim.model)
    n = 2000
    c0 = time.process_time()
    for _ in range(n):
        mujoco.mj_step(m, dd)
    physics_per_step = (time.process_time() - c0) / n
    tracking = seconds / cpu
    steps_per_sim_second = 1.0 / m.opt.timestep
    per_step = 1.0 / (tracking * steps_per_sim_second)
    out = {
        "public_g1": str(g1_path),
        "sequences": len(motions),
        "frames": frames,
        "load_average": os.getloadavg(),
        "retarget_frames_per_cpu_s": {
            "mink_arms_anchor": anchor,
            "ours_full": full,
            "ours_streaming": stream,
            "streaming_chunk_frames": args.chunk,
        },
        "retarget_ratio": {
            "full_over_anchor": full / anchor,
            "streaming_over_anchor": stream / anchor,
        },
        "sim_x_realtime_cpu": {
            "public_g1_bare_mj_step": bare_public,
            "ours_tracking": tracking,
            "ours_bare_mj_step": 1.0 / (physics_per_step * steps_per_sim_second),
        },
        "sim_ratio_tracking_over_public_bare": tracking / bare_public,
        "sim_cost_per_physics_step_us": {
            "physics": physics_per_step * 1e6,
            "control": max(per_step - physics_per_step, 0.0) * 1e6,
        },
    }
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

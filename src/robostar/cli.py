"""The ``robostar`` command: the everyday jobs as subcommands (``robostar <job> --help``).

    robostar generate "Where is the library?" --out lib.npz       # text -> 133-D motion (+tokens)
    robostar retarget lib.npz --out lib_joints.csv                # motion -> robot joints
    robostar simulate lib_joints.csv --render lib.mp4             # joints -> MuJoCo tracking
    robostar export lib.npz --pose lib.pose --smplx lib_smplx.npz # motion -> other formats
    robostar evaluate ... | record ... | replay ... | launch ... | say ... | demo ...
    robostar train-tokenizer ... | train-generator ... | make-synthsign ...

``generate``, ``retarget``, ``simulate`` and ``export`` are defined here; the others are the
``main`` of a module of this package (``robostar launch`` = :mod:`robostar.launch`, ...) called
with the remaining arguments, so ``robostar demo --help`` is the demo's own help. Nothing here
needs the source checkout: every job works from a wheel, from any directory.

Motion files exchanged between the subcommands are ``.npz`` with ``data`` (T, 133) float32
[rad], ``fps`` and ``text`` (and, from ``generate``, the token pyramid per scale and part).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
from pathlib import Path

import numpy as np

__all__ = ["main", "read_motion", "write_motion"]

# job -> (module whose main(argv) runs it, one line for --help)
JOBS: dict[str, tuple[str, str]] = {
    "launch": ("robostar.launch", "start the node graph (sim or hardware bridge)"),
    "say": ("robostar.say", "publish a sentence for the graph to sign (--wait: until signed)"),
    "record": ("robostar.record", "record the graph's topics to a rosbag2 bag (--recover BAG)"),
    "replay": ("robostar.replay", "play a bag back on its topics"),
    "demo": ("robostar.demo", "speak a sentence, run the graph, write video, plots and bag"),
    "evaluate": ("robostar.evaluate", "Table 1 metrics of generators on a split"),
    "train-tokenizer": ("robostar.train_tokenizer", "train the part-wise FSQ tokenizer"),
    "train-generator": ("robostar.train_generator", "train the next-scale generator"),
    "make-synthsign": ("robostar.make_synthsign", "write the SynthSign corpus to disk"),
    "transcribe": ("robostar.transcribe", "speech files -> text with the ASR stage"),
    "adapt-asr": ("robostar.adapt_asr", "adapt the ASR's acoustic model to a speaker"),
    "ablate": ("robostar.ablate", "the ablation study (resumable)"),
    "fake-g1": ("robostar_sim.fake_g1", "a loopback fake G1 behind Unitree's DDS topics"),
}


def write_motion(
    path: str | Path, data: np.ndarray, fps: float, text: str = "", **extra: np.ndarray
) -> Path:
    """Save a motion (T, 133) [rad] with its fps and text (+ extra arrays) as npz."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        path, data=np.asarray(data, np.float32), fps=np.float32(fps), text=np.str_(text), **extra
    )
    return path


def read_motion(path: str | Path):
    """Load a motion npz written by :func:`write_motion` -> Motion."""
    from robostar_core.motion import Motion

    z = np.load(path)
    if "data" not in z or "fps" not in z:
        raise SystemExit(f"robostar: {path} is not a motion file (needs 'data' and 'fps')")
    return Motion(
        z["data"].astype(np.float32),
        fps=float(z["fps"]),
        text=str(z["text"]) if "text" in z else "",
        name=Path(path).stem,
    )


def cmd_generate(args: argparse.Namespace) -> int:
    import dataclasses

    from robostar_generator.assets import default_generator as default_checkpoint
    from robostar_generator.model import Sampling, SignGenerator
    from robostar_generator.spelling import plan_spelling, splice_plan
    from robostar_generator.token_stream import known_word_test

    gen = SignGenerator.load(args.checkpoint or default_checkpoint(), device=args.device)
    known = None if args.no_fingerspell else known_word_test(gen)  # the dictionary, cues or not
    check = None
    if args.sign_check and getattr(gen, "retriever", None) is not None:
        from robostar_generator.sign_check import SignCheck

        check = SignCheck(gen.tokenizer, gen.retriever)
    if args.no_retrieval:
        gen.retriever = None
    if args.greedy:
        gen.sampling = Sampling()
    if args.guidance is not None:
        gen.sampling = dataclasses.replace(gen.sampling, guidance=args.guidance)
    plan = plan_spelling(args.text, known) if known is not None else None
    model_text, length = (args.text, args.length)
    if plan is not None:
        model_text, length = plan.model_input(args.text, args.length)
    [g] = gen.generate([model_text], lengths=None if length is None else [length])
    data, spelled, scales, put_in = g.motion.data, [], g.scales, []
    if check is not None:  # every dictionary word signed (as the generator node does)
        amended, inserts = check.amend(g.scales[-1], model_text)
        if inserts:
            scales = check.pyramid(amended, tuple(g.divisors))
            data = check.decode(amended)
            put_in = [{"word": i.key, "at_token": i.token, "tokens": i.tokens} for i in inserts]
    if plan is not None and plan.words:
        data, placed = splice_plan(data, plan, fps=g.motion.fps)
        spelled = [
            {"word": w.word, "letters": "".join(w.symbols), "frames": [s, s + len(w.data)]}
            for w, s in placed
        ]
    extra = {f"tokens_{m}_{p}": scales[m][p] for m in range(len(scales)) for p in scales[m]}
    out = write_motion(
        args.out, data, g.motion.fps, args.text, divisors=np.array(g.divisors), **extra
    )
    print(
        json.dumps(
            {
                "text": args.text,
                "model_text": g.text,
                "frames": len(data),
                "fingerspelled": spelled,
                "signs_put_in": put_in,
                "fps": g.motion.fps,
                "scale_lengths": [len(s["body"]) for s in scales],
                "retrieved": g.retrieved,
                "sampling": dataclasses.asdict(gen.sampling),
                "out": str(out),
            }
        )
    )
    return 0


def cmd_retarget(args: argparse.Namespace) -> int:
    from robostar.export import write_joint_csv
    from robostar_retarget.retargeter import Retargeter
    from robostar_retarget.robot import load_robot

    model, spec = load_robot(args.robot or None)
    traj = Retargeter(spec, model=model).retarget(read_motion(args.motion))
    out = write_joint_csv(
        traj.names, traj.positions, traj.fps, args.out, velocities=traj.velocities
    )
    print(
        json.dumps(
            {
                "frames": traj.n_frames,
                "joints": len(traj.names),
                "out": str(out),
                "report": traj.report.summary(),
            },
            default=str,
        )
    )
    return 0


def _read_joint_csv(path: str | Path) -> tuple[list[str], np.ndarray, float]:
    import csv

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    if header[0] != "time_s":
        raise SystemExit(f"robostar: {path} is not a joint CSV (first column must be time_s)")
    names = [h for h in header[1:] if not h.endswith("_vel")]
    table = np.array(rows[1:], dtype=np.float64)
    fps = 1.0 / float(np.median(np.diff(table[:, 0]))) if len(table) > 1 else 24.0
    return names, table[:, 1 : 1 + len(names)], fps


def cmd_simulate(args: argparse.Namespace) -> int:
    if args.render:
        os.environ.setdefault("MUJOCO_GL", "osmesa")
    from robostar_sim.model import default_model_path
    from robostar_sim.sim import G1Sim

    names, q, fps = _read_joint_csv(args.joints)
    sim = G1Sim(args.robot or default_model_path())
    metrics, result = sim.evaluate(names, q, fps)
    out = {"metrics": vars(metrics), "fps": fps, "frames": len(q)}
    if args.render:
        from robostar_sim.render import render_trajectory

        out["video"] = str(
            render_trajectory(sim.sim_model, result.names, result.executed, fps, args.render)
        )
    print(json.dumps(out, default=float))
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from robostar.export import write_pose, write_smplx_npz, write_smplx_pkl

    motion = read_motion(args.motion)
    written = {}
    if args.pose:
        written["pose"] = str(write_pose(motion, args.pose, layout_name=args.pose_layout))
    if args.smplx:
        written["smplx"] = str(write_smplx_npz(motion, args.smplx, style=args.smplx_style))
    if args.how2sign:
        written["how2sign_csv"] = str(write_smplx_pkl(motion, args.how2sign))
    if not written:
        raise SystemExit("robostar export: give at least one of --pose, --smplx, --how2sign")
    print(json.dumps(written))
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="robostar",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n\n", 1)[1],
    )
    sub = ap.add_subparsers(dest="job", required=True, metavar="JOB")
    g = sub.add_parser("generate", help="text -> 133-D sign motion (+ token pyramid)")
    g.add_argument("text")
    g.add_argument("--out", type=Path, default=Path("motion.npz"))
    g.add_argument("--checkpoint", default="", help="generator checkpoint (default: embedded)")
    g.add_argument("--length", type=int, default=None, help="finest-scale length L_M [tokens]")
    g.add_argument("--device", default="cpu")
    g.add_argument("--no-retrieval", action="store_true")
    g.add_argument(
        "--sign-check",
        action="store_true",
        help="put in the dictionary sign of a word the motion leaves out (off by default: "
        "it costs accuracy on ordinary sentences, see docs/model_card.md)",
    )
    g.add_argument(
        "--no-fingerspell", action="store_true",
        help="do not fingerspell words the sign dictionary lacks (names, numbers)",
    )  # fmt: skip
    g.add_argument(
        "--guidance", type=float, default=None,
        help="classifier-free guidance scale (1 = off; default: the checkpoint's tuned value)",
    )  # fmt: skip
    g.add_argument("--greedy", action="store_true", help="the paper's plain argmax decoding")
    g.set_defaults(fn=cmd_generate)
    r = sub.add_parser("retarget", help="motion npz -> robot joint CSV")
    r.add_argument("motion", type=Path)
    r.add_argument("--out", type=Path, default=Path("joints.csv"))
    r.add_argument("--robot", default="", help="robot MJCF (default: embedded G1 + hands)")
    r.set_defaults(fn=cmd_retarget)
    s = sub.add_parser("simulate", help="joint CSV -> MuJoCo torque-PD tracking (+ video)")
    s.add_argument("joints", type=Path)
    s.add_argument("--render", type=Path, default=None, help="write an .mp4 / .gif")
    s.add_argument("--robot", default="", help="robot scene MJCF")
    s.set_defaults(fn=cmd_simulate)
    e = sub.add_parser("export", help="motion npz -> .pose / SMPL-X npz / How2Sign layout")
    e.add_argument("motion", type=Path)
    e.add_argument("--pose", type=Path, default=None, help=".pose file (pose-format)")
    e.add_argument(
        "--pose-layout", choices=("holistic", "compact"), default="holistic",
        help="MediaPipe Holistic as sign.mt's files (default) or the compact 12+2x21 points",
    )  # fmt: skip
    e.add_argument("--smplx", type=Path, default=None, help="SMPL-X animation npz")
    e.add_argument(
        "--smplx-style", choices=("amass", "smplx"), default="amass",
        help="AMASS keys (Blender add-on, aitviewer; default) or smplx forward keywords",
    )  # fmt: skip
    e.add_argument("--how2sign", type=Path, default=None, help="root folder of the layout")
    e.set_defaults(fn=cmd_export)
    for job, (_module, summary) in JOBS.items():
        sub.add_parser(job, help=f"{summary} (its own --help)", add_help=False)
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in JOBS:
        module = importlib.import_module(JOBS[argv[0]][0])
        sys.argv = [f"robostar {argv[0]}", *argv[1:]]  # for argparse's usage line
        return int(module.main(argv[1:]) or 0)
    args = build_parser().parse_args(argv)
    return int(args.fn(args))


if __name__ == "__main__":
    sys.exit(main())

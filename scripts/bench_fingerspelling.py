#!/usr/bin/env python
"""Benchmark fingerspelling in the product path; prints one JSON object.

For ``--words`` random words (letters A-Z, 3-8 long, seed ``--seed``) put in everyday
sentences, the generator (``--generator``, default the embedded model) plans what to spell and
generates the rest as a token stream (``robostar_generator.token_stream``), the streaming token
decoder decodes it and the fingerspelling splicer inserts the letters, exactly as the retarget
node does. Reported:

* ``letters``: the letters read back from the decoded motion's right hand
  (``read_letters``: hold detection + nearest letter, J/Z by their movement) against the word,
  as the share found in order (mean, min, share of words >= 90 %), and the confusions;
* ``timing``: letters per second as performed (configured: 4, the DePaul ASL project's fluent
  rate), how far the splice point moved from the predicted frame [frames];
* ``smoothness``: the largest frame-to-frame change of the arm joints and of the right hand
  [rad] within the transitions into and out of the spelled words, against the 99th
  percentile and the maximum of the model's own motion;
* ``robot``: each word retargeted frame by frame to the G1 + Wuji right hand; the fingertip
  error at the end of each letter's hold [mm] and the share of letters whose robot fingertips
  are nearest that letter's targets among all 26;
* ``seconds_per_sentence``: generation + decoding + splicing on this machine.

``--figure PATH`` also draws one word letter by letter: the human right hand (front view)
above the robot hand at the end of each hold.

Example: ``python scripts/bench_fingerspelling.py --words 50 --figure fs.png``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

PARTS = {"arms": slice(0, 30), "right_hand": slice(75, 120)}  # 133-D slices compared
TEMPLATES = ("my name is {w}", "I like {w} very much", "where is {w}", "{w} is my friend")


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--generator", default="default", help="checkpoint dir or 'default'")
    p.add_argument("--words", type=int, default=50, help="random words to spell")
    p.add_argument("--seed", type=int, default=0, help="seed of the random words")
    p.add_argument("--threads", type=int, default=1, help="torch / BLAS threads")
    p.add_argument("--no-robot", action="store_true", help="skip the robot-hand section")
    p.add_argument("--figure", default="", help="draw one word letter by letter to this PNG")
    p.add_argument("--figure-word", default="JAZZY", help="the word drawn by --figure")
    return p.parse_args()


def main() -> int:
    args = _parse()
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(args.threads)
    import json
    import time
    from collections import Counter

    import numpy as np
    import torch
    from tqdm import tqdm

    from robostar_core.motion.fingerspelling import (
        LETTERS,
        StreamSplicer,
        collapse_doubles,
        default_alphabet,
        letter_accuracy,
        read_letters,
    )
    from robostar_generator.assets import default_generator
    from robostar_generator.model import SignGenerator
    from robostar_generator.token_stream import known_word_test, token_stream
    from robostar_generator.tokenizer import StreamingDecoder

    torch.set_num_threads(args.threads)
    ckpt = default_generator() if args.generator == "default" else Path(args.generator)
    gen = SignGenerator.load(ckpt)
    known = known_word_test(gen)
    if known is None:
        print(f"{ckpt} has no sign dictionary: nothing to fingerspell", file=sys.stderr)
        return 2
    rng = np.random.default_rng(args.seed)
    words = [
        "".join(rng.choice(list(LETTERS), size=int(rng.integers(3, 9)))) for _ in range(args.words)
    ]
    runs = []
    for i, word in enumerate(tqdm(words, desc="sentences", file=sys.stderr)):
        text = TEMPLATES[i % len(TEMPLATES)].format(w=word.lower())
        t0 = time.perf_counter()
        chunks = list(token_stream(gen, text, known=known))
        decoder, fed, out = StreamingDecoder(gen.tokenizer), 0, []
        splicer = StreamSplicer(chunks[0].spelled, fps=chunks[0].motion_fps)
        model_frames = []
        for c in chunks:
            finest = c.finest()
            new = {p: v[fed:] for p, v in finest.items()}
            fed = int(c.finest_available)
            f = decoder.push(new)
            model_frames.append(f)
            out.append(splicer.push(f))
        f = decoder.finish()
        model_frames.append(f)
        out += [splicer.push(f), splicer.finish()]
        seconds = time.perf_counter() - t0
        data = np.concatenate(out)
        [(spelled, start)] = [(w, s) for w, s in splicer.placed if w.word == word.lower()]
        planned = next(f for w, f in chunks[0].spelled if w == word.lower())
        runs.append(
            {
                "word": word,
                "text": text,
                "data": data,
                "model": np.concatenate(model_frames),
                "spelled": spelled,
                "start": start,
                "planned": planned,
                "seconds": seconds,
            }
        )

    fps = float(chunks[0].motion_fps)
    scores, confusions, moved, lps = [], Counter(), [], []
    steps_in: dict[str, list] = {p: [] for p in PARTS}
    steps_model: dict[str, list] = {p: [] for p in PARTS}
    for r in runs:
        sw, s = r["spelled"], r["start"]
        seg = r["data"][s : s + len(sw.data)]
        read = read_letters(seg)
        truth = collapse_doubles(sw.symbols)
        scores.append(letter_accuracy(truth, read))
        if len(read) == len(truth):
            confusions.update(f"{a}->{b}" for a, b in zip(truth, read, strict=True) if a != b)
        a, b = sw.holds[0][0], sw.holds[-1][1]
        lps.append(len(sw.symbols) / ((b - a) / fps))
        # where the splice went vs. the predicted frame: the first frame that differs
        model = r["model"]
        n = min(len(model), len(r["data"]))
        diff = np.flatnonzero(np.any(model[:n] != r["data"][:n], axis=1))
        cut = int(diff[0]) if len(diff) else n
        moved.append(cut - r["planned"])
        end = s + len(sw.data)
        for part, dims in PARTS.items():  # transitions in [cut - 1, s], out [end - 1, end + 24]
            step = np.abs(np.diff(r["data"][:, dims], axis=0)).max(axis=1)
            win = np.r_[step[max(0, cut - 1) : s + 1], step[max(0, end - 1) : end + 25]]
            steps_in[part].append(float(win.max()))
            steps_model[part].append(np.abs(np.diff(model[:, dims], axis=0)).max(axis=1))
    scores_arr = np.array(scores)
    report: dict = {
        "generator": str(ckpt),
        "words": len(runs),
        "letters": {
            "accuracy_mean": float(scores_arr.mean()),
            "accuracy_min": float(scores_arr.min()),
            "share_of_words_at_least_90pct": float((scores_arr >= 0.9).mean()),
            "confusions": dict(confusions.most_common(10)),
        },
        "timing": {
            "letters_per_second_configured": 4.0,
            "letters_per_second_performed_mean": float(np.mean(lps)),
            "splice_moved_frames_mean_abs": float(np.mean(np.abs(moved))),
            "splice_moved_frames_max_abs": int(np.max(np.abs(moved))),
        },
        "smoothness": {
            part: {
                "max_step_in_transitions_rad": float(np.max(steps_in[part])),
                "model_motion_step_p99_rad": float(
                    np.percentile(np.concatenate(steps_model[part]), 99)
                ),
                "model_motion_step_max_rad": float(np.concatenate(steps_model[part]).max()),
            }
            for part in PARTS
        },
        "seconds_per_sentence": float(np.mean([r["seconds"] for r in runs])),
    }

    if not args.no_robot:
        from robostar_retarget.letter_check import check_spelled_word, nearest_letters
        from robostar_retarget.retargeter import Retargeter

        rt = Retargeter()
        poses = default_alphabet().poses
        errors, hits = [], []
        for r in tqdm(runs, desc="robot", file=sys.stderr):
            sw, s = r["spelled"], r["start"]
            holds = [(a + s, b + s) for a, b in sw.holds]
            res = check_spelled_word(rt, r["data"], list(sw.symbols), holds, fps=fps)
            errors += [x.mean_tip_error_mm for x in res]
            seen = nearest_letters(rt, res, poses)
            hits += [x.letter == c for x, c in zip(res, seen, strict=True)]
        report["robot"] = {
            "fingertip_error_mm_mean": float(np.mean(errors)),
            "fingertip_error_mm_p95": float(np.percentile(errors, 95)),
            "letters_nearest_own_targets": float(np.mean(hits)),
        }

    if args.figure:
        report["figure"] = str(_figure(args.figure_word, Path(args.figure)))
    print(json.dumps(report, indent=1))
    return 0


def _figure(word: str, path: Path) -> Path:
    """Human right hand (front view) above the robot hand at the end of each letter's hold."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import mujoco
    import numpy as np

    from robostar_core.motion.fingerspelling import Fingerspeller
    from robostar_core.motion.fk import BuiltinSkeleton
    from robostar_core.robot import EMBEDDED_SCENE
    from robostar_retarget.retargeter import Retargeter

    sp = Fingerspeller()
    w = sp.spell(word)
    rest = np.zeros(133, np.float32)
    frames = [b - 1 for _, b in w.holds]
    kp = BuiltinSkeleton().forward(w.data).hand_keypoints("right")  # (T, 21, 3)
    rt = Retargeter()
    rt.reset()
    q = np.stack([r.positions for r in rt.retarget_frames(np.r_[rest[None], w.data], fps=w.fps)])[
        1:
    ]
    model = mujoco.MjModel.from_xml_path(str(EMBEDDED_SCENE))
    data = mujoco.MjData(model)
    adr = [model.joint(n).qposadr[0] for n in rt.spec.joint_names]
    renderer = mujoco.Renderer(model, height=320, width=320)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.azimuth, cam.elevation = 0.45, 180.0, 0.0
    fig, axes = plt.subplots(2, len(frames), figsize=(2.2 * len(frames), 4.6), squeeze=False)
    chains = [
        [0, 1, 2, 3, 4],
        [0, 5, 6, 7, 8],
        [0, 9, 10, 11, 12],
        [0, 13, 14, 15, 16],
        [0, 17, 18, 19, 20],
    ]
    for k, (sym, t) in enumerate(zip(w.symbols, frames, strict=True)):
        ax = axes[0, k]
        p = kp[t] - kp[t, 0]
        for c in chains:
            ax.plot(-p[c, 0], p[c, 1], "-o", ms=2, lw=1.5)  # the viewer's view: mirror x
        ax.set_aspect("equal")
        ax.set_xlim(-0.12, 0.12)
        ax.set_ylim(-0.04, 0.2)
        ax.axis("off")
        ax.set_title(sym)
        data.qpos[adr] = q[t]
        mujoco.mj_forward(model, data)
        cam.lookat[:] = data.body("right_finger3_link1").xpos
        renderer.update_scene(data, camera=cam)
        axes[1, k].imshow(renderer.render())
        axes[1, k].axis("off")
    renderer.close()
    fig.text(0.005, 0.75, "human", rotation=90, fontsize=9, va="center")
    fig.text(0.005, 0.27, "robot", rotation=90, fontsize=9, va="center")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


if __name__ == "__main__":
    sys.exit(main())

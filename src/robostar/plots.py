"""Pictures people look at: the token pyramid of a sentence, reference vs measured joints,
the exported .pose frame beside the robot, training curves, the evaluation table.

matplotlib with the Agg backend (headless); each function writes one PNG and returns its
path.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robostar_core.interfaces import UtteranceTokens

__all__ = [
    "last_per_step",
    "plot_joint_tracking",
    "plot_side_by_side",
    "plot_token_pyramid",
    "plot_training_curves",
    "pose_file_frame",
]

PART_TITLES = {"body": "body (+face)", "left_hand": "left hand", "right_hand": "right hand"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt, fig, path: str | Path) -> Path:
    """Lay out, write (creating the folder) and close a figure; returns the path."""
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_token_pyramid(pyr: UtteranceTokens, path: str | Path) -> Path:
    """Scales (rows, coarse at the top) x finest-scale time, one panel per part.

    Each token of scale m covers d_m finest positions, so the pyramid is drawn on the
    finest time axis: a coarse token is a wide cell. Colour = code id / vocabulary size.
    """
    plt = _pyplot()
    L = pyr.finest_length
    fig, axes = plt.subplots(3, 1, figsize=(10, 5.5), sharex=True)
    for ax, part in zip(axes, ("body", "left_hand", "right_hand"), strict=True):
        img = np.full((len(pyr.scale_lengths), L), np.nan)
        for m, L_m in enumerate(pyr.scale_lengths):
            tok = pyr.scale(m)[part]
            for r in range(len(tok)):
                a = (r * L) // L_m  # the finest positions this token summarises
                b = -(-((r + 1) * L) // L_m)
                img[m, a:b] = tok[r] / pyr.vocab_sizes[part]
        ax.imshow(img, aspect="auto", cmap="viridis", interpolation="nearest", vmin=0, vmax=1)
        ax.set_yticks(
            range(len(pyr.divisors)),
            [f"d={d} ({n})" for d, n in zip(pyr.divisors, pyr.scale_lengths, strict=True)],
        )
        ax.set_title(f"{PART_TITLES[part]}: {pyr.vocab_sizes[part]} codes", fontsize=9)
    axes[-1].set_xlabel(f"finest-scale position (1 token = {pyr.frames_per_token} frames)")
    fig.suptitle(f"token pyramid: {pyr.text[:70]!r}", fontsize=10)
    return _save(plt, fig, path)


def plot_joint_tracking(
    names: Sequence[str],
    t_ref: np.ndarray,
    q_ref: np.ndarray,
    t_meas: np.ndarray,
    q_meas: np.ndarray,
    path: str | Path,
    *,
    joints: Sequence[str] | None = None,
) -> Path:
    """Reference (dashed) vs measured (solid) joint angles [deg] over time [s].

    Args:
        names: column names of ``q_ref`` and ``q_meas``.
        t_ref, q_ref: reference stamps (T_r,) [s] and positions (T_r, n) [rad].
        t_meas, q_meas: measured stamps (T_m,) [s] and positions (T_m, n) [rad].
        joints: which joints to draw (default: the right arm and two right-hand joints).
    """
    plt = _pyplot()
    names = list(names)
    if joints is None:
        joints = [
            n
            for n in names
            if n.startswith("right_") and ("shoulder" in n or "elbow" in n or "wrist" in n)
        ] + [n for n in names if n in ("right_finger2_joint1", "right_finger1_joint1")]
    joints = [j for j in joints if j in names][:9]
    fig, axes = plt.subplots(
        len(joints), 1, figsize=(9, 1.3 * len(joints) + 0.6), sharex=True, squeeze=False
    )
    t0 = min(float(t_ref[0]) if len(t_ref) else np.inf, float(t_meas[0]) if len(t_meas) else np.inf)
    for ax, j in zip(axes[:, 0], joints, strict=True):
        i = names.index(j)
        ax.plot(t_meas - t0, np.degrees(q_meas[:, i]), lw=1.2, label="measured")
        ax.plot(t_ref - t0, np.degrees(q_ref[:, i]), "--", lw=1.0, label="reference")
        ax.set_ylabel(
            j.replace("_joint", "").replace("right_", "R "), fontsize=7, rotation=0, ha="right"
        )
        ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle("joint references vs measured joint states [deg]", fontsize=10)
    return _save(plt, fig, path)


def plot_eval_table(report: dict, path: str | Path) -> Path:
    """The evaluation table (``robostar evaluate --json``) as three bar panels.

    Geometry (DTW-PA-JPE / DTW-JPE, body and hand [m], lower is better), back-translation
    BLEU-1..4 (GT dashed), and dynamics (Dynamic Degree, Magnitude Ratio, Freeze-tail; GT's
    reference values dashed).
    """
    plt = _pyplot()
    methods = report["methods"]
    names = list(methods)
    panels = [
        (
            "geometry [m] (lower is better)",
            ["pa_body", "pa_hand", "jpe_body", "jpe_hand"],
            ["PA body", "PA hand", "JPE body", "JPE hand"],
        ),
        (
            "back-translation BLEU",
            ["bleu1", "bleu2", "bleu3", "bleu4"],
            ["B-1", "B-2", "B-3", "B-4"],
        ),
        (
            "dynamics",
            ["dynamic_degree", "magnitude_ratio", "freeze_tail"],
            ["Dynamic", "Magnitude", "Freeze-tail"],
        ),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    width = 0.8 / max(1, len(names))
    for ax, (title, keys, labels) in zip(axes, panels, strict=True):
        x = np.arange(len(keys))
        for i, name in enumerate(names):
            vals = [methods[name].get(k, np.nan) for k in keys]
            ax.bar(x + i * width, vals, width, label=name)
        gt = report.get("gt", {})
        for j, k in enumerate(keys):
            if k in gt:
                ax.hlines(
                    gt[k], j - 0.1, j + 0.1 + width * len(names), colors="k", linestyles="--", lw=1
                )
        ax.set_xticks(x + width * (len(names) - 1) / 2, labels, fontsize=8)
        ax.set_title(title, fontsize=9)
    axes[0].legend(fontsize=7)
    fig.suptitle(
        f"{report.get('source', '')} {report.get('split', '')}: "
        f"{report.get('n_sequences', '?')} sequences (GT dashed)",
        fontsize=10,
    )
    return _save(plt, fig, path)


def last_per_step(rows: list[dict]) -> list[dict]:
    """Log rows in update order, one per ``step``: the last one logged.

    A resumed run restarts from its last checkpoint and logs again the updates it had done after
    it; the rerun's rows replace the first run's.
    """
    by_step = {r["step"]: r for r in rows}
    return [by_step[s] for s in sorted(by_step)]


def plot_training_curves(log_path: str | Path, path: str | Path) -> Path:
    """Loss curves and validation numbers of a generator run (its ``log.jsonl``).

    Left: the training loss and the finest-scale cross-entropy per part against updates.
    Right: validation DTW-JPE body and hand [m] and, on a second axis, the own-sentence top-1
    (text dependence) at every evaluation.
    """
    import json

    plt = _pyplot()
    rows = [json.loads(line) for line in Path(log_path).read_text().splitlines() if line.strip()]
    train = last_per_step([r for r in rows if "loss" in r and "eval" not in r])
    evals = last_per_step([r for r in rows if "eval" in r])
    fig, (ax_l, ax_r) = plt.subplots(1, 2, figsize=(11, 4))
    steps = [r["step"] for r in train]
    ax_l.plot(steps, [r["loss"] for r in train], label="total loss", lw=1.2)
    for part in ("body", "left_hand", "right_hand"):
        key = f"ce_finest_{part}"
        ax_l.plot(steps, [r.get(key, np.nan) for r in train], label=f"CE finest {part}", lw=0.8)
    ax_l.set_xlabel("update")
    ax_l.set_title("training")
    ax_l.legend(fontsize=7)
    if evals:
        es = [r["step"] for r in evals]
        for key, label in (("jpe_body", "DTW-JPE body"), ("jpe_hand", "DTW-JPE hand")):
            ax_r.plot(es, [r["eval"].get(key, np.nan) for r in evals], "o-", label=label)
        ax_r.set_ylabel("DTW-JPE [m]")
        ax_r.set_xlabel("update")
        twin = ax_r.twinx()
        twin.plot(es, [r["eval"].get("own_top1", np.nan) for r in evals], "s--", color="k",
                  label="own top-1")  # fmt: skip
        twin.set_ylim(0, 1)
        twin.set_ylabel("own-sentence top-1")
        ax_r.legend(loc="upper left", fontsize=7)
        twin.legend(loc="upper right", fontsize=7)
    ax_r.set_title("validation (generation)")
    return _save(plt, fig, path)


def pose_file_frame(pose_path: str | Path, index: int) -> np.ndarray:
    """Frame ``index`` of a ``.pose`` file as pose-format's own ``PoseVisualizer`` draws it:
    an RGB image (H, W, 3) uint8 on the file's canvas (what sign.mt's tools would show).

    Components in metres (MediaPipe's ``POSE_WORLD_LANDMARKS``) are left out: drawn on the
    pixel canvas they would all land in its top-left corner."""
    import itertools

    from pose_format import Pose
    from pose_format.pose_visualizer import PoseVisualizer

    pose = Pose.read(Path(pose_path).read_bytes())
    n = pose.body.data.shape[0]
    if not 0 <= index < n:
        raise IndexError(f"frame {index} outside the {n} frames of {pose_path}")
    image_space = [c.name for c in pose.header.components if "WORLD" not in c.name]
    if len(image_space) < len(pose.header.components):
        pose = pose.get_components(image_space)
    frame = next(itertools.islice(PoseVisualizer(pose).draw(), index, None))
    return np.ascontiguousarray(np.asarray(frame, dtype=np.uint8)[..., ::-1])  # BGR -> RGB


def plot_side_by_side(
    images: Sequence[np.ndarray], titles: Sequence[str], path: str | Path, *, suptitle: str = ""
) -> Path:
    """RGB images (H_i, W_i, 3) in one row with a title each (e.g. the ``.pose`` frame beside
    the robot at the same instant)."""
    if len(images) != len(titles) or not images:
        raise ValueError(f"{len(images)} images for {len(titles)} titles")
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(images), figsize=(3.6 * len(images), 3.9))
    for ax, img, title in zip(np.atleast_1d(axes), images, titles, strict=True):
        ax.imshow(img)
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    return _save(plt, fig, path)

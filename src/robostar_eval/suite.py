"""Everything of paper Table 1 for one split: GT reference row and any number of methods.

:class:`EvalSuite` holds the references of a split (FK joints, dynamics calibration, GT
back-translation), each computed once and cached on disk, and scores predictions:
geometry and dynamics at their native lengths, BLEU after linear resampling to the
reference length. Predictions come as arrays, a folder/file of ``.npz`` motions
(:func:`load_predictions`) or a generator checkpoint (:func:`generate_predictions`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from robostar_core.motion import layout
from robostar_core.motion.fk import BuiltinSkeleton, Skeleton
from robostar_core.motion.motion import Motion
from robostar_eval.dynamics import (
    DynamicsReference,
    dynamics_scores,
    fit_reference,
    zscore_stats,
)
from robostar_eval.exceptions import CheckpointError, InvalidInputError, MismatchError
from robostar_eval.geometry import MetricJoints, geometry_scores
from robostar_eval.text_dependence import text_dependence

__all__ = ["EvalSuite", "generate_predictions", "load_predictions"]

_JOINT_FIELDS = ("body", "root", "body_fit", "left_hand", "right_hand")


def _digest(*parts: object) -> str:
    h = hashlib.sha1()
    for p in parts:
        if isinstance(p, np.ndarray):
            h.update(np.ascontiguousarray(p, dtype=np.float32).tobytes())
        else:
            h.update(repr(p).encode())
    return h.hexdigest()[:16]


def _check_prediction(x: np.ndarray, name: str) -> np.ndarray:
    x = np.asarray(x, dtype=np.float32)
    if x.ndim != 2 or x.shape[1] != layout.DIM or x.shape[0] < 2:
        raise InvalidInputError(f"prediction {name!r} must be (T>=2, {layout.DIM}), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InvalidInputError(f"prediction {name!r} holds NaN or inf values")
    return x


def load_predictions(path: str | Path, names: Sequence[str]) -> list[np.ndarray]:
    """Predicted motions for the sequences ``names``, in that order.

    ``path`` is a folder of ``<name>.npz`` files (array ``motion`` or ``data``, (T, 133)) or
    one ``.npz`` file with one (T, 133) array per sequence name.

    Raises:
        CheckpointError: the path does not exist; MismatchError: a name is missing.
    """
    path = Path(path)
    out = []
    if path.is_dir():
        missing = [n for n in names if not (path / f"{n}.npz").is_file()]
        if missing:
            raise MismatchError(f"{len(missing)} predictions missing in {path}, e.g. {missing[:3]}")
        for n in names:
            with np.load(path / f"{n}.npz") as f:
                key = "motion" if "motion" in f else "data" if "data" in f else None
                if key is None:
                    raise CheckpointError(f"{path / n}.npz has no 'motion' or 'data' array")
                out.append(_check_prediction(f[key], n))
        return out
    if path.is_file():
        with np.load(path) as f:
            missing = [n for n in names if n not in f]
            if missing:
                raise MismatchError(
                    f"{len(missing)} predictions missing in {path}, e.g. {missing[:3]}"
                )
            return [_check_prediction(f[n], n) for n in names]
    raise CheckpointError(f"no predictions at {path}")


def generate_predictions(
    checkpoint: str | Path,
    texts: Sequence[str],
    *,
    batch_size: int = 16,
    device: str = "cpu",
    progress: bool = False,
    sampling: Any = None,
    product: bool = False,
    sign_check: bool = False,
) -> list[np.ndarray]:
    """Motions for ``texts`` from a :class:`SignGenerator` checkpoint (lengths predicted;
    ``sampling``: a :class:`~robostar_generator.model.Sampling`, ``None`` = the checkpoint's).

    ``product``: each sentence goes the product's way, :func:`~robostar_generator.token_stream.
    token_stream` as the generator node runs it (words the sign dictionary lacks left out of the
    model's text and fingerspelled in; with ``sign_check``, the sign check putting in the signs
    of words the motion leaves out), decoded from its complete pyramid; off, the model reads
    the whole sentence (as it was trained), in batches.
    """
    from robostar_generator.model.sign_generator import SignGenerator

    gen = SignGenerator.load(checkpoint, device=device)
    if sampling is not None:
        gen.sampling = sampling
    if product or sign_check:
        check = None
        if sign_check and getattr(gen, "retriever", None) is not None:
            from robostar_generator.sign_check import SignCheck

            check = SignCheck(gen.tokenizer, gen.retriever)
        return [
            product_motion(gen, t, check=check)
            for t in tqdm(texts, desc="generate (product)", disable=not progress)
        ]
    out: list[np.ndarray] = []
    for s in tqdm(range(0, len(texts), batch_size), desc="generate", disable=not progress):
        batch = list(texts[s : s + batch_size])
        out += [g.motion.data for g in gen.generate(batch)]
    return out


def product_motion(generator: Any, text: str, *, check: Any = None) -> np.ndarray:
    """(T, 133) motion of ``text`` as the nodes make it: the generator node's token stream
    (its fingerspelling plan; ``check``: a :class:`~robostar_generator.sign_check.SignCheck`,
    ``None`` = off, the node's default), decoded whole, the spelled words spliced in as the
    retarget node does."""
    import torch

    from robostar_core.motion.fingerspelling import insert
    from robostar_generator.token_stream import known_word_test, token_stream

    *_, last = token_stream(generator, text, known=known_word_test(generator), check=check)
    finest = {p: torch.as_tensor(t, dtype=torch.long)[None] for p, t in last.finest().items()}
    with torch.no_grad():
        data = generator.tokenizer.decode(finest, [last.finest_length])[0].cpu().numpy()
    if last.spelled:
        data, _ = insert(data, last.spelled, fps=last.motion_fps)
    return data


class EvalSuite:
    """The references of one split and the scoring of predictions against them.

    Args:
        gt: the split's reference motions (T_i >= 2 frames, with their texts).
        stats_motions: motions for the dynamics z-normalisation statistics (the training
            split, paper A.5); default the GT itself.
        skeleton: FK backend (default :class:`BuiltinSkeleton`).
        backtranslator: a frozen :class:`~robostar_eval.backtranslate.BackTranslator`
            or ``None`` (no BLEU columns).
        cache_dir: where GT joints, dynamics calibration and GT BLEU are cached.
        drop_constant_dims: leave dimensions of zero training variance out of the dynamics
            (see :func:`~robostar_eval.dynamics.fit_reference`; paper: off).
        workers: processes for the geometric metrics.
        progress: tqdm bars.
        block: references per prediction of the text-dependence columns (20).
        word_recall: :class:`~robostar_eval.word_recall.WordRecall` scorers (the
            split's sign dictionary; one, several feature spaces, or ``None``) for the
            word-recall columns.
    """

    def __init__(
        self,
        gt: Sequence[Motion],
        *,
        stats_motions: Sequence[np.ndarray] | None = None,
        skeleton: Skeleton | None = None,
        backtranslator=None,
        cache_dir: str | Path | None = None,
        drop_constant_dims: bool = False,
        workers: int = 1,
        progress: bool = False,
        block: int = 20,
        word_recall=None,
    ) -> None:
        if len(gt) == 0:
            raise InvalidInputError("the reference split is empty")
        self.gt = list(gt)
        self.skeleton = skeleton or BuiltinSkeleton()
        self.backtranslator = backtranslator
        self.cache_dir = Path(cache_dir) if cache_dir else None
        self.progress = progress
        self.workers = workers
        self.drop_constant_dims = drop_constant_dims
        self.block = block
        if word_recall is None:
            word_recall = []
        self.word_recall = (
            list(word_recall) if isinstance(word_recall, list | tuple) else [word_recall]
        )
        self.names = [m.name or f"seq_{i:05d}" for i, m in enumerate(self.gt)]
        self.texts = [m.text for m in self.gt]
        self._key = _digest(type(self.skeleton).__name__, *[m.data for m in self.gt])
        self.gt_joints = self._cached_joints()
        stats_src = stats_motions if stats_motions is not None else [m.data for m in self.gt]
        self.reference = self._cached_reference(stats_src)

    # --- cached references --------------------------------------------------------------
    def _cache(self, name: str) -> Path | None:
        if self.cache_dir is None:
            return None
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        return self.cache_dir / name

    def joints(self, motions: Sequence[np.ndarray], desc: str = "fk") -> list[MetricJoints]:
        """FK metric joints of (T, 133) motions."""
        return [
            MetricJoints.from_motion(m, self.skeleton)
            for m in tqdm(motions, desc=desc, disable=not self.progress)
        ]

    def _cached_joints(self) -> list[MetricJoints]:
        path = self._cache(f"gt_fk_{self._key}.npz")
        if path is not None and path.is_file():
            with np.load(path) as f:
                cuts = np.cumsum(f["lengths"])[:-1]
                cols = {k: np.split(f[k], cuts) for k in _JOINT_FIELDS}
            return [
                MetricJoints(**{k: cols[k][i] for k in _JOINT_FIELDS}) for i in range(len(self.gt))
            ]
        joints = self.joints([m.data for m in self.gt], desc="fk gt")
        if path is not None:
            arrays = {k: np.concatenate([getattr(j, k) for j in joints]) for k in _JOINT_FIELDS}
            np.savez(path, lengths=np.array([j.n_frames for j in joints]), **arrays)
        return joints

    def _cached_reference(self, stats_src: Sequence[np.ndarray]) -> DynamicsReference:
        key = _digest(
            self._key, self.drop_constant_dims, *[np.asarray(m)[::7] for m in stats_src],
            len(stats_src),
        )  # fmt: skip
        path = self._cache(f"dynamics_ref_{key}.json")
        if path is not None and path.is_file():
            return DynamicsReference.from_json(json.loads(path.read_text()))
        mean, std = zscore_stats(stats_src)
        ref = fit_reference(
            [m.data for m in self.gt], mean=mean, std=std, drop_constant=self.drop_constant_dims
        )
        if path is not None:
            path.write_text(json.dumps(ref.to_json()))
        return ref

    # --- rows ------------------------------------------------------------------------------
    def gt_row(self) -> dict[str, float]:
        """Dynamics of GT against itself and the GT back-translation BLEU (reference row)."""
        row = dynamics_scores([m.data for m in self.gt], self.reference).summary()
        for scorer in self.word_recall:  # the metric's ceiling on this split
            row |= scorer.score([m.data for m in self.gt], self.texts).summary()
        if self.backtranslator is not None:
            bt_sha = getattr(self.backtranslator, "sha256", None)  # only loaded ones are cached
            path = self._cache(f"gt_bleu_{self._key}_{bt_sha[:16]}.json") if bt_sha else None
            if path is not None and path.is_file():
                row |= json.loads(path.read_text())
            else:
                bleu, _ = self.backtranslator.bleu(
                    [m.data for m in self.gt], self.texts, progress=self.progress
                )
                row |= bleu
                if path is not None:
                    path.write_text(json.dumps(bleu))
        return row

    def score(self, predictions: Sequence[np.ndarray]) -> tuple[dict[str, float], dict]:
        """All metrics of predictions paired with the GT sequences (same order).

        Returns:
            the summary row and details (per-sequence geometry, hypotheses, timings).
        """
        if len(predictions) != len(self.gt):
            raise MismatchError(f"{len(predictions)} predictions for {len(self.gt)} references")
        preds = [_check_prediction(p, n) for p, n in zip(predictions, self.names, strict=True)]
        pred_joints = self.joints(preds, "fk pred")
        geo = geometry_scores(
            pred_joints, self.gt_joints, workers=self.workers, progress=self.progress
        )
        row = geo.summary() | dynamics_scores(preds, self.reference).summary()
        if len(preds) >= 2:
            dep = text_dependence(pred_joints, self.gt_joints, block=self.block)
            row |= dep.summary()
        details: dict = {
            "geometry_per_sequence": {k: v.tolist() for k, v in geo.per_sequence.items()},
            "seconds": geo.seconds,
        }
        for scorer in self.word_recall:
            words = scorer.score(preds, self.texts)
            row |= words.summary()
            details[f"words_missed_{words.space}"] = [[self.names[i], w] for i, w in words.missed]
        if self.backtranslator is not None:
            bleu, hyps = self.backtranslator.bleu(
                preds, self.texts, lengths=[m.n_frames for m in self.gt], progress=self.progress
            )
            row |= bleu
            details["hypotheses"] = hyps
        return row, details

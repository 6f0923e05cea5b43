"""Validation by generation (appendix A.3: checkpoints are selected by generation quality).

For a set of validation sentences the generator runs exactly as at inference (predicted
lengths, greedy decoding unless told otherwise, retrieval without dropout); the decoded motions
are scored against the references with DTW-JPE [m] of :mod:`robostar_eval` (body +
mean hand, summed; lower is better), and the text dependence (own-sentence top-1, own/other
ratio) is reported. :func:`tune_guidance` picks the classifier-free guidance scale the same way.
References default to the tokenizer's reconstruction of the ground-truth finest tokens when raw
motions are not given. The teacher-forced validation loss and the finest-scale greedy token
accuracy at the true lengths are reported alongside (with ``metric="loss"`` nothing is
decoded: the accuracy is NaN and left out of ``details``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from robostar_generator.model.config import PARTS
from robostar_generator.model.sampling import Sampling
from robostar_training.dataset import TokenizedExample, collate


@dataclass
class ValidationResult:
    """Validation numbers; ``metric`` (lower is better) drives early stopping.

    Attributes:
        loss: teacher-forced total loss (mean over batches).
        token_accuracy: greedy finest-scale accuracy at the true lengths, mean over parts.
        metric: DTW-JPE body + hand [m] (``metric_name`` says which metric it is).
        details: the individual numbers.
    """

    loss: float
    token_accuracy: float
    metric: float
    metric_name: str
    details: dict[str, float] = field(default_factory=dict)


@torch.no_grad()
def validate(
    generator,
    examples: Sequence[TokenizedExample],
    *,
    references: Sequence[np.ndarray] | None = None,
    batch_size: int = 16,
    metric: str = "dtw_jpe",
    sampling: Sampling | None = None,
) -> ValidationResult:
    """Score ``generator`` (a :class:`~robostar_generator.model.SignGenerator`) on examples.

    Args:
        examples: tokenised validation sentences.
        references: optional raw (T, 133) motions aligned with ``examples``.
        metric: ``"dtw_jpe"`` (generation, the paper's selection) or ``"loss"`` (the
            teacher-forced validation loss, cheaper).
        sampling: decoding controls of the generations (default the paper's greedy argmax).
    """
    sampling = Sampling() if sampling is None else sampling
    net = generator.network.eval()
    dev = generator.device
    losses, accs = [], []
    preds: list[np.ndarray] = []
    for s in range(0, len(examples), batch_size):
        chunk = list(examples[s : s + batch_size])
        batch = collate(chunk, prompt=lambda t: generator.prompt(t)[0]).to(dev)
        cues = generator.cues(batch.prompts)
        enc = net.condition(
            net.encode_prompts(batch.prompts), None if cues is None else cues.to(dev)
        )
        losses.append(float(net(enc, batch.scales, batch.lengths).total))
        if metric == "loss":
            continue
        finest = net.decode(enc, batch.lengths)[-1]
        for p in PARTS:
            valid = torch.arange(finest[p].shape[1])[None] < batch.lengths.cpu()[:, None]
            accs.append(float((finest[p] == batch.scales[-1][p].cpu())[valid].float().mean()))
        texts = [ex.text for ex in chunk]
        preds += [g.motion.data for g in generator.generate(texts, sampling=sampling)]
    loss, acc = float(np.mean(losses)), float(np.mean(accs)) if accs else float("nan")
    details = {"val_loss": loss} | ({"token_accuracy": acc} if accs else {})
    if metric == "loss":
        return ValidationResult(loss, acc, loss, "val_loss", details)
    if references is None:
        references = [generator.decode_motion(ex.scales[-1]).data for ex in examples]
    scores = generation_scores(preds, references)
    details |= scores
    return ValidationResult(loss, acc, scores["jpe_body"] + scores["jpe_hand"],
                            "dtw_jpe_body+hand", details)  # fmt: skip


def generation_scores(
    predictions: Sequence[np.ndarray], references: Sequence[np.ndarray]
) -> dict[str, float]:
    """DTW-JPE / PA-JPE body and hand [m] of (T_i, 133) generations against their references,
    and (for >= 2 pairs) the text dependence: own-sentence top-1 and own/other cost ratio."""
    from robostar_eval.geometry import MetricJoints, geometry_scores
    from robostar_eval.text_dependence import text_dependence

    pred_joints = [MetricJoints.from_motion(np.asarray(x)) for x in predictions]
    ref_joints = [MetricJoints.from_motion(np.asarray(x)) for x in references]
    out = geometry_scores(pred_joints, ref_joints).summary()
    if len(pred_joints) >= 2:
        out |= text_dependence(pred_joints, ref_joints).summary()
    return out


@dataclass
class SamplingSearch:
    """The outcome of :func:`tune_guidance`: every candidate's scores and the chosen scale.

    Attributes:
        rows: ``[{"guidance": w, "jpe_body": ..., "jpe_hand": ..., "own_top1": ..., ...}]``.
        best: the guidance scale with the lowest DTW-JPE body + hand.
    """

    rows: list[dict[str, float]]
    best: float


@torch.no_grad()
def tune_guidance(
    generator,
    texts: Sequence[str],
    references: Sequence[np.ndarray],
    scales: Sequence[float],
    *,
    batch_size: int = 16,
    progress: bool = False,
) -> SamplingSearch:
    """Pick the classifier-free guidance scale of greedy decoding on validation sentences.

    Each scale w in ``scales`` decodes ``texts`` (argmax, predicted lengths) and is scored by
    :func:`generation_scores` against ``references`` (raw validation motions); the best is
    the lowest DTW-JPE body + hand. Tune on validation, never on test.
    """
    if len(texts) != len(references) or not texts:
        raise ValueError(f"{len(texts)} texts for {len(references)} references")
    from tqdm.auto import tqdm

    rows = []
    for w in tqdm(list(scales), desc="guidance", disable=not progress):
        samp = Sampling(guidance=float(w))
        preds: list[np.ndarray] = []
        for s in range(0, len(texts), batch_size):
            batch = list(texts[s : s + batch_size])
            preds += [g.motion.data for g in generator.generate(batch, sampling=samp)]
        rows.append({"guidance": float(w)} | generation_scores(preds, references))
    best = min(rows, key=lambda r: r["jpe_body"] + r["jpe_hand"])
    return SamplingSearch(rows, best["guidance"])

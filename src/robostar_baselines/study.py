"""The ablation study: train and evaluate every variant under one shared budget.

For each seed: the FSQ and VQ-VAE part tokenizers are trained (same architecture, same
codebook sizes, hence the same compression ratio), every requested variant
(:mod:`~robostar_baselines.variants`) is trained for the same number of updates at
the same batch size and learning rate, then evaluated on the test split with the evaluation
package: DTW-PA-JPE / DTW-JPE (body, mean hand) [m, cumulative along the DTW path] and the
motion dynamics (Dynamic Degree, Magnitude Ratio, Freeze-tail; z-statistics from the training
split with the std floored at :data:`DYNAMICS_STD_FLOOR`, tau from the test GT). Generation runs
as at inference: predicted lengths (length head, EOS token or progress counter), greedy
decoding, retrieval without dropout.

The ``ours`` row is today's recipe, the one the embedded default was trained with (its model
card): a frozen MiniLM text encoder, the retrieval cue memory (K = 12 cues at their native
length, relative time, prototypes trimmed of rest), prompt dropout for classifier-free guidance
(evaluated at the default's guidance 2.5), a cosine learning rate with warm-up, the hold-gated
causal FSQ tokenizer; every other next-scale row changes one thing from it.

Budget scaling: the SC / GCC schedules (paper: warm-up 2000 / 1000 and ramp 6000 / 5000
updates) are multiplied by ``updates / schedule_budget``: 32,000 keeps the default's own
proportions (8,000 updates at ``--schedule-scale 0.25``), 100,000 the paper's.

Everything lands in ``out_dir`` (``results.jsonl``, checkpoints, logs); finished
(variant, seed) pairs are skipped on a rerun with the same options.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from robostar_baselines.errors import BaselineConfigError, BaselineInputError
from robostar_baselines.progressive import ProgressiveConfig, ProgressiveTransformer
from robostar_baselines.soke import SOKEConfig, SOKEGenerator
from robostar_baselines.store import ResultsStore, fingerprint, result_key
from robostar_baselines.variants import BY_NAME, VARIANTS, Variant, get_variant
from robostar_core.motion import Motion, layout
from robostar_generator.model.sampling import Sampling
from robostar_training.baselines import BaselineTrainConfig, train_baseline

PAPER_UPDATES = 100_000
DEFAULT_SCHEDULE_BUDGET = 32_000
"""Updates over which the paper's SC / GCC schedule lengths are kept as they are: the embedded
default's run (8,000 updates, ``--schedule-scale 0.25``)."""
DYNAMICS_STD_FLOOR = 1e-2
"""Floor on the dynamics z-normalisation std [rad or unitless]. The paper's 1e-8 assumes every
dimension moves in the data; SynthSign holds (near-)constant dimensions whose tiny generated
deviations would otherwise dominate r_t (Magnitude Ratios in the thousands). Same floor as the
tokenizer's normaliser."""
BITS_PER_VALUE = 32  # float32 motion values, for the compression ratio


@dataclass
class ModelSize:
    """Width and depth of the motion decoder and of the from-scratch text encoder (used only
    when the study's ``backbone`` is ``"scratch"``). The small size is the embedded default's
    decoder."""

    d_model: int = 192
    n_layers: int = 3
    n_heads: int = 4
    d_ff: int = 768
    encoder_width: int = 64
    encoder_layers: int = 2
    encoder_heads: int = 4


def _default_sizes() -> dict[str, ModelSize]:
    return {
        "small": ModelSize(),
        "large": ModelSize(256, 4, 4, 1024, 128, 3, 4),
    }


@dataclass
class StudyConfig:
    """Options of one study run.

    Attributes:
        out_dir: checkpoints, logs and ``results.jsonl``.
        report_dir: where :func:`~robostar_baselines.report.write_report` writes.
        seeds: one full repetition per seed (tokenizers included).
        variants: names from :data:`~robostar_baselines.variants.VARIANTS`.
        n_train, n_test: first n clips of the splits (``None`` = all); ``max_frames`` drops
            longer clips first [frames].
        tokenizers: ``{"fsq": path, "vq": path}`` of trained ``MotionTokenizer`` checkpoints
            to use as they are (their sha256 enters the fingerprint); a kind not named here is
            trained by the study with the four options below.
        tokenizer_updates, tokenizer_width, tokenizer_depth, tokenizer_batch: tokenizers.
        updates, batch_size, lr, lr_backbone: the shared generator / baseline budget.
        lr_schedule, warmup_updates: the learning-rate schedule (``robostar_training.schedule``).
        schedule_budget: SC / GCC schedule lengths are the paper's x ``updates /
            schedule_budget`` (see the module docstring).
        dropout: decoder dropout; sizes: the ``small`` / ``large`` model sizes.
        backbone, freeze_backbone: the text encoder of every model (``"minilm"`` frozen: the
            default's; ``"scratch"``: a small byte-level encoder trained with the model).
        retrieval_k, retrieval_tokens, retrieval_memory, relative_time, trim_prototypes: the
            cue memory of the next-scale rows (``GeneratorConfig``; the SOKE row serialises
            the paper's K = 3 cues of 10 tokens into its prompt, as SOKE does).
        uncond_prob, guidance: prompt dropout in training and the classifier-free guidance
            scale used to evaluate the next-scale rows (1.0 = plain argmax).
        max_tokens: the generators' length limit [finest tokens] (frames: 4x).
        ckpt_every: updates between resumable saves of a training run (an interrupted study
            continues the variant it was training).
        eval_batch: sentences per generation batch.
        back_translator: a frozen :class:`~robostar_eval.BackTranslator` directory;
            when set, every row also gets corpus BLEU-1..4 of its back-translated test motions
            (generated motions resampled to the reference length, paper A.5). ``None``: no BLEU.
        progress: tqdm bars.
    """

    out_dir: str = "runs/ablations"
    report_dir: str = "docs/ablations"
    seeds: tuple[int, ...] = (0,)
    variants: tuple[str, ...] = tuple(v.name for v in VARIANTS)
    n_train: int | None = None
    n_test: int | None = 60
    max_frames: int = 400
    tokenizers: dict[str, str] = field(default_factory=dict)
    tokenizer_updates: int = 1200
    tokenizer_width: int = 96
    tokenizer_depth: int = 2
    tokenizer_batch: int = 16
    updates: int = 3000
    batch_size: int = 16
    lr: float = 5e-4
    lr_backbone: float = 2e-5
    lr_schedule: str = "cosine"
    warmup_updates: int = 300
    schedule_budget: int = DEFAULT_SCHEDULE_BUDGET
    dropout: float = 0.1
    sizes: dict[str, ModelSize] = field(default_factory=_default_sizes)
    backbone: str = "minilm"
    freeze_backbone: bool = True
    retrieval_k: int = 12
    retrieval_tokens: int = 0
    retrieval_memory: bool = True
    relative_time: bool = True
    trim_prototypes: float | None = 0.5
    uncond_prob: float = 0.1
    guidance: float = 2.5
    max_tokens: int = 100
    ckpt_every: int = 250
    eval_batch: int = 8
    back_translator: str | None = None
    progress: bool = True

    def __post_init__(self) -> None:
        self.seeds = tuple(int(s) for s in self.seeds)
        self.variants = tuple(self.variants)
        self.sizes = {
            k: ModelSize(**v) if isinstance(v, dict) else v for k, v in self.sizes.items()
        }
        for name in self.variants:
            get_variant(name)
        if not self.seeds or not self.variants:
            raise BaselineConfigError("a study needs at least one seed and one variant")
        for name in ("updates", "batch_size", "tokenizer_updates", "max_tokens", "eval_batch"):
            if int(getattr(self, name)) < 1:
                raise BaselineConfigError(f"{name}={getattr(self, name)} must be >= 1")
        if self.max_frames > 4 * self.max_tokens:
            raise BaselineConfigError(
                f"max_frames={self.max_frames} exceeds 4 x max_tokens={4 * self.max_tokens}"
            )
        unknown = set(self.tokenizers) - {"fsq", "vq"}
        if unknown:
            raise BaselineConfigError(f"tokenizers: unknown kinds {sorted(unknown)} (fsq, vq)")
        for kind, path in self.tokenizers.items():
            if not Path(path).is_file():
                raise BaselineConfigError(f"tokenizers[{kind!r}]: no checkpoint at {path}")
        if self.backbone not in ("minilm", "scratch"):
            raise BaselineConfigError(f"backbone {self.backbone!r} not in ('minilm', 'scratch')")
        if not (self.guidance > 0 and self.schedule_budget >= 1 and self.retrieval_k >= 1):
            raise BaselineConfigError(
                f"guidance={self.guidance}, schedule_budget={self.schedule_budget}, "
                f"retrieval_k={self.retrieval_k} must be positive"
            )
        if set(self.sizes) != {"small", "large"}:
            raise BaselineConfigError(
                f"sizes must define 'small' and 'large', got {set(self.sizes)}"
            )

    @classmethod
    def quick(cls, **overrides: Any) -> StudyConfig:
        """The whole study on a tiny subset (minutes on 2 CPU cores; used by the tests): today's
        recipe with a small from-scratch text encoder, tiny models and a constant lr."""
        base: dict[str, Any] = dict(
            backbone="scratch",
            freeze_backbone=False,
            lr_schedule="constant",
            warmup_updates=0,
            schedule_budget=PAPER_UPDATES,
            n_train=24,
            n_test=4,
            max_frames=96,
            tokenizer_updates=15,
            tokenizer_width=16,
            tokenizer_depth=1,
            tokenizer_batch=8,
            updates=12,
            batch_size=8,
            lr=3e-3,
            lr_backbone=3e-3,
            dropout=0.0,
            sizes={
                "small": ModelSize(32, 1, 2, 64, 32, 1, 2),
                "large": ModelSize(48, 2, 2, 96, 48, 1, 2),
            },
            max_tokens=24,
            eval_batch=4,
        )
        base.update(overrides)
        return cls(**base)

    def budget(self) -> dict[str, Any]:
        """The options that change results (hashed into the store's fingerprint)."""
        d = asdict(self)
        for k in (
            "out_dir", "report_dir", "seeds", "variants", "progress", "eval_batch", "ckpt_every",
        ):  # fmt: skip
            d.pop(k)
        d["tokenizers"] = {  # the checkpoints' content, not where this checkout keeps them
            kind: hashlib.sha256(Path(p).read_bytes()).hexdigest()[:16]
            for kind, p in sorted(self.tokenizers.items())
        }
        if self.back_translator:  # the judge's weights, not where this checkout keeps them
            weights = Path(self.back_translator) / "backtranslator.pt"
            d["back_translator"] = hashlib.sha256(weights.read_bytes()).hexdigest()[:16]
        return d


@dataclass
class Corpus:
    """Sentences with motion: train / test splits and the isolated-sign dictionary.

    Attributes:
        train, test: ``Motion`` clips (``data`` (T, 133) [rad], ``text``).
        dictionary: word -> isolated-sign ``Motion`` instances (for retrieval).
        name: a label for the report (and the results store's fingerprint: it names the
            corpus' content fingerprint where there is one).
    """

    train: list[Motion]
    test: list[Motion]
    dictionary: dict[str, list[Motion]] = field(default_factory=dict)
    name: str = "corpus"

    def subset(self, n_train: int | None, n_test: int | None, max_frames: int) -> Corpus:
        """Clips of at most ``max_frames`` frames (at least 2), then the first n of each split."""

        def pick(clips: list[Motion], n: int | None, split: str) -> list[Motion]:
            ok = [c for c in clips if 2 <= len(c.data) <= max_frames and c.text.strip()]
            if not ok:
                raise BaselineInputError(
                    f"no {split} clip of 2..{max_frames} frames with text in corpus {self.name!r}"
                )
            return ok if n is None else ok[:n]

        return Corpus(
            pick(self.train, n_train, "train"),
            pick(self.test, n_test, "test"),
            self.dictionary,
            self.name,
        )


def load_synth_corpus(
    seed: int = 0,
    *,
    n_sentences: int = 3000,
    max_seconds: float = 11.0,
    n_train: int | None = None,
    n_test: int | None = None,
    instances_per_word: int = 4,
    augment_seeds: Sequence[int] = (),
    full_dictionary: bool = False,
    cache_dir: str | Path | None = None,
) -> Corpus:
    """SynthSign train / test clips and the dictionary of the retrieval cues.

    The defaults are SynthSign's own, i.e. the corpus the embedded default was trained on
    (its fingerprint is in the corpus name, hence in the results store's fingerprint).

    Args:
        seed: corpus seed; n_sentences, max_seconds, instances_per_word: passed to ``SynthSign``.
        n_train, n_test: first n sentences of each split (``None`` = all).
        augment_seeds: add the training sentences of these corpus seeds (the same signs, new
            sentences and signers; every held-out sentence of ``seed`` removed:
            :func:`robostar_data.synth.augment.augmentation_motions`), as the default's recipe.
        full_dictionary: every lexicon word (as the default's retriever); else only the words
            the used sentences' glosses contain.
        cache_dir: SynthSign's npz cache (``None``: rendered in memory).
    """
    try:
        from robostar_data.synth import SynthSign
        from robostar_data.synth.augment import augmentation_motions
    except ImportError as exc:
        raise BaselineInputError(
            f"the SynthSign corpus is not available ({exc}); pass a How2Sign-layout --data dir"
        ) from None
    kw: dict[str, Any] = dict(
        n_sentences=n_sentences, max_seconds=max_seconds, instances_per_word=instances_per_word
    )
    synth = SynthSign.cached(cache_dir, seed, **kw) if cache_dir else SynthSign(seed, **kw)
    train = synth.split("train")[:n_train]
    test = synth.split("test")[:n_test]
    name = synth.fingerprint()
    if augment_seeds:
        extra, used_fp = augmentation_motions(synth, augment_seeds, cache_dir=cache_dir)
        train = list(train) + extra
        name += " + train of " + ", ".join(f"{k}-{v.split('-')[-1]}" for k, v in used_fp.items())
    if full_dictionary:
        dictionary = synth.dictionary()
    else:
        used = synth.sentence_objects("train")[:n_train] + synth.sentence_objects("test")[:n_test]
        words = sorted({g for s in used for g in s.gloss if not g.startswith("fs-")})
        dictionary = synth.dictionary(words)
    return Corpus(train, test, dictionary, name)


def load_dir_corpus(root: str | Path) -> Corpus:
    """A How2Sign-layout directory (``robostar_data.how2sign.load_split``)."""
    from robostar_data.how2sign import load_split

    return Corpus(load_split(root, "train"), load_split(root, "test"), {}, str(root))


def compression_ratio(factor: int, vocab_sizes: dict[str, int]) -> float:
    """Raw float32 bits of ``factor`` frames x 133 values over the bits of one token position
    (``ceil(log2 K_p)`` per part); the paper's 740.17 for factor 4 and K = 96/192/192."""
    bits = sum(math.ceil(math.log2(k)) for k in vocab_sizes.values())
    return factor * layout.DIM * BITS_PER_VALUE / bits


class Study:
    """Runs :class:`StudyConfig` on a :class:`Corpus`; results go to ``results.jsonl``."""

    def __init__(self, config: StudyConfig, corpus: Corpus) -> None:
        self.config = config
        self.corpus = corpus.subset(config.n_train, config.n_test, config.max_frames)
        self.out = Path(config.out_dir)
        opts = config.budget() | {"corpus": corpus.name, "n_dict": len(corpus.dictionary)}
        self.store = ResultsStore(self.out / "results.jsonl", fingerprint(opts))
        self._tokenizers: dict[tuple[str, int], Any] = {}
        self._retrievers: dict[tuple[str, int], Any] = {}
        self._examples: dict[tuple[str, int, tuple[int, ...]], list] = {}
        self._dyn_ref = None
        self._bt = None
        self._word_recall: Any = False  # False: not built yet; None: no dictionary

    # --- shared pieces -----------------------------------------------------------------
    def dynamics_reference(self):
        """z-statistics of the training split, tau and GT magnitude of the test split."""
        if self._dyn_ref is None:
            from robostar_eval import fit_reference, zscore_stats

            mean, std = zscore_stats([m.data for m in self.corpus.train])
            std = np.maximum(std, DYNAMICS_STD_FLOOR)
            self._dyn_ref = fit_reference([m.data for m in self.corpus.test], mean=mean, std=std)
        return self._dyn_ref

    def back_translator(self):
        """The frozen judge of the BLEU columns (``None`` when the config names none)."""
        if self._bt is None and self.config.back_translator:
            from robostar_eval.backtranslate import BackTranslator

            self._bt = BackTranslator.load(self.config.back_translator)
        return self._bt

    def word_recall(self, motions: Sequence[np.ndarray]) -> dict[str, float]:
        """Word recall of test motions against the corpus dictionary's signs
        (:mod:`robostar_eval.word_recall`; {} without a dictionary)."""
        if self._word_recall is False:
            self._word_recall = None
            if self.corpus.dictionary:
                from robostar_baselines.lexicon import LexiconConcatenation
                from robostar_eval.word_recall import WordRecall

                lexicon = LexiconConcatenation(self.corpus.dictionary, fingerspell=False)
                n = min(20, len(lexicon.signs) - 1)
                self._word_recall = WordRecall.from_lexicon(lexicon, n_distractors=max(1, n))
        if self._word_recall is None:
            return {}
        texts = [m.text for m in self.corpus.test]
        return self._word_recall.score(list(motions), texts).summary()

    def bleu(self, motions: Sequence[np.ndarray], *, resample: bool) -> dict[str, float]:
        """Corpus BLEU-1..4 of back-translated test motions ({} without a back-translator)."""
        bt = self.back_translator()
        if bt is None:
            return {}
        lengths = [len(m.data) for m in self.corpus.test] if resample else None
        scores, _ = bt.bleu(list(motions), [m.text for m in self.corpus.test], lengths=lengths)
        return scores

    def tokenizer(self, kind: str, seed: int):
        """The trained ``kind`` ("fsq" / "vq") tokenizer of ``seed`` (trained on first use)."""
        from robostar_generator.tokenizer import MotionTokenizer, TokenizerConfig
        from robostar_training.tokenizer import TokenizerTrainConfig, train_tokenizer

        if (kind, seed) in self._tokenizers:
            return self._tokenizers[(kind, seed)]
        cfg = self.config
        key = result_key(f"tokenizer_{kind}", seed)
        run = self.out / "tokenizers" / f"{kind}_seed{seed}"
        row = self.store.get(key)
        given = cfg.tokenizers.get(kind)
        if given is not None and row is not None:
            tok = MotionTokenizer.load(given)
        elif row is not None and (run / "best.pt").is_file():
            tok = MotionTokenizer.load(run / "best.pt")
        elif given is not None:  # a trained checkpoint: scored, not retrained
            tok = MotionTokenizer.load(given).eval()
            if tok.config.quantizer != kind:
                raise BaselineConfigError(
                    f"tokenizers[{kind!r}] = {given} is a {tok.config.quantizer} tokenizer"
                )
            self.store.add(
                key,
                {
                    "variant": f"tokenizer_{kind}",
                    "seed": seed,
                    "type": "tokenizer",
                    "checkpoint": _portable(given),
                    "provenance": dict(getattr(tok, "provenance", {}) or {}),
                    "metrics": self._tokenizer_metrics(tok),
                    "curve": [],
                },
            )
        else:
            torch.manual_seed(seed)
            t0 = time.perf_counter()
            res = train_tokenizer(
                [m.data for m in self.corpus.train],
                None,
                model_config=TokenizerConfig(
                    width=cfg.tokenizer_width,
                    latent_dim=cfg.tokenizer_width,
                    depth=cfg.tokenizer_depth,
                    quantizer=kind,
                ),
                train_config=TokenizerTrainConfig(
                    epochs=10**6,
                    max_updates=cfg.tokenizer_updates,
                    batch_size=cfg.tokenizer_batch,
                    crop_frames=64,
                    seed=seed,
                    eval_every_epochs=0,
                    progress=cfg.progress,
                ),
                out_dir=run,
                device="cpu",
            )
            tok = res.tokenizer.eval()
            self.store.add(
                key,
                {
                    "variant": f"tokenizer_{kind}",
                    "seed": seed,
                    "type": "tokenizer",
                    "wall_s": round(time.perf_counter() - t0, 2),
                    "metrics": self._tokenizer_metrics(tok),
                    "curve": [
                        {"step": h["step"], "loss": h["loss"]} for h in res.history if "loss" in h
                    ],
                },
            )
        self._tokenizers[(kind, seed)] = tok
        return tok

    def _tokenizer_metrics(self, tok) -> dict[str, float]:
        """Reconstruction of the test split, compression ratio and code utilisation."""
        from robostar_generator.tokenizer.metrics import evaluate_reconstruction

        recon = evaluate_reconstruction(tok, [m.data for m in self.corpus.test])
        return {
            "norm_mae": recon["norm_mae"],
            "norm_rmse": recon["norm_rmse"],
            "compression_ratio": compression_ratio(tok.factor, tok.vocab_sizes),
            **{k: v for k, v in recon.items() if k.startswith("utilisation")},
        }

    def retriever(self, kind: str, seed: int, *, paper: bool = False):
        """Dictionary prototypes coded by the ``kind`` tokenizer (``None`` without a dictionary):
        the study's cue settings, or with ``paper`` the paper's K = 3 cues of 10 tokens per
        part (what a prompt can hold: the SOKE row)."""
        from robostar_generator.model.retrieval import build_from_motions

        key = (kind, seed, paper)
        if key not in self._retrievers:
            cfg = self.config
            d = self.corpus.dictionary
            opts: dict[str, Any] = (
                {"top_k": 3, "tokens_per_part": 10}
                if paper
                else {"top_k": cfg.retrieval_k, "tokens_per_part": cfg.retrieval_tokens}
            )
            self._retrievers[key] = (
                build_from_motions(
                    d, self.tokenizer(kind, seed), trim_fraction=cfg.trim_prototypes, **opts
                )
                if d
                else None
            )
        return self._retrievers[key]

    def examples(self, kind: str, seed: int, divisors: tuple[int, ...]) -> list:
        """Tokenised training pyramids of the ``kind`` tokenizer for ``divisors``."""
        from robostar_training import tokenize_motions

        k = (kind, seed, tuple(divisors))
        if k not in self._examples:
            self._examples[k] = tokenize_motions(
                self.corpus.train,
                self.tokenizer(kind, seed),
                divisors,
                max_tokens=self.config.max_tokens,
                progress=False,
            )
        return self._examples[k]

    # --- building the variants ---------------------------------------------------------
    def backbone_config(self, size: ModelSize):
        """The text encoder of every row: the study's ``backbone`` (MiniLM: the default's)."""
        from robostar_generator.model import BackboneConfig

        if self.config.backbone == "minilm":
            return BackboneConfig(kind="minilm", frozen=self.config.freeze_backbone)
        return BackboneConfig(
            kind="scratch",
            scratch_width=size.encoder_width,
            scratch_layers=size.encoder_layers,
            scratch_heads=size.encoder_heads,
            max_length=512,
        )

    def generator_config(self, variant: Variant, vocab_sizes: dict[str, int]):
        """The :class:`GeneratorConfig` (architecture) of a next-scale variant."""
        from robostar_generator.model import GeneratorConfig

        cfg = self.config
        size = cfg.sizes[variant.size]
        return GeneratorConfig(
            divisors=variant.divisors,
            vocab_sizes=dict(vocab_sizes),
            d_model=size.d_model,
            n_layers=size.n_layers,
            n_heads=size.n_heads,
            d_ff=size.d_ff,
            dropout=cfg.dropout,
            max_tokens=cfg.max_tokens,
            retrieval=variant.retrieval,
            retrieval_top_k=cfg.retrieval_k,
            retrieval_tokens=cfg.retrieval_tokens,
            retrieval_memory=cfg.retrieval_memory,
            relative_time=cfg.relative_time,
            backbone=self.backbone_config(size),
        )

    def objective(self, variant: Variant):
        """The :class:`Objective` of a next-scale variant: its SC / GCC switches, the prompt
        dropout, the schedules scaled to the study's update budget (see module)."""
        from robostar_generator.model import Objective

        cfg = self.config
        return Objective(
            self_conditioning=variant.self_conditioning,
            context_corruption=variant.context_corruption,
            uncond_prob=cfg.uncond_prob,
        ).with_schedule_scale(cfg.updates / cfg.schedule_budget)

    def build(self, variant: Variant, seed: int):
        """A freshly initialised model of ``variant`` and its training examples."""
        cfg = self.config
        size = cfg.sizes[variant.size]
        torch.manual_seed(seed)
        if variant.kind == "progressive":
            pc = ProgressiveConfig(
                d_model=size.d_model,
                n_layers=size.n_layers,
                n_heads=size.n_heads,
                d_ff=size.d_ff,
                dropout=cfg.dropout,
                max_frames=cfg.max_frames,
                backbone=self.backbone_config(size),
            )
            return ProgressiveTransformer.build(pc, [m.data for m in self.corpus.train]), list(
                self.corpus.train
            )
        tok = self.tokenizer(variant.tokenizer, seed)
        paper = variant.kind == "soke"
        retr = self.retriever(variant.tokenizer, seed, paper=paper) if variant.retrieval else None
        if variant.kind == "soke":
            sc = SOKEConfig(
                vocab_sizes=dict(tok.vocab_sizes),
                d_model=size.d_model,
                n_layers=size.n_layers,
                n_heads=size.n_heads,
                d_ff=size.d_ff,
                dropout=cfg.dropout,
                max_tokens=cfg.max_tokens,
                retrieval=variant.retrieval,
                backbone=self.backbone_config(size),
            )
            return SOKEGenerator.build(sc, tok, retr), self.examples(variant.tokenizer, seed, (1,))
        from robostar_generator.model import SignGenerator

        gc = self.generator_config(variant, tok.vocab_sizes)
        gen = SignGenerator.build(gc, tok, retr, objective=self.objective(variant))
        return gen, self.examples(variant.tokenizer, seed, variant.divisors)

    # --- training and evaluation -------------------------------------------------------
    def train(self, variant: Variant, seed: int, model, examples, run: Path) -> list[dict]:
        """Train ``model`` under the shared budget; returns the loss curve rows."""
        cfg = self.config
        if variant.kind == "next_scale":
            from robostar_training import GeneratorTrainConfig, Trainer

            tc = GeneratorTrainConfig(
                out_dir=str(run),
                max_updates=cfg.updates,
                batch_size=cfg.batch_size,
                lr_new=cfg.lr,
                lr_backbone=cfg.lr_backbone,
                lr_schedule=cfg.lr_schedule,
                warmup_updates=cfg.warmup_updates,
                eval_every=10**9,
                log_every=max(1, cfg.updates // 50),
                seed=seed,
                amp=False,
                resume=True,
                ckpt_every=cfg.ckpt_every,
                progress=cfg.progress,
            )
            if not (run / "last.pt").is_file():  # a fresh run: no rows of an older attempt
                (run / "log.jsonl").unlink(missing_ok=True)
            Trainer(model, examples, [], tc).fit()
            import json

            rows = [json.loads(x) for x in (run / "log.jsonl").read_text().splitlines()]
            return [r for r in rows if "loss" in r]
        tc = BaselineTrainConfig(
            max_updates=cfg.updates,
            batch_size=cfg.batch_size,
            lr_new=cfg.lr,
            lr_backbone=cfg.lr_backbone,
            lr_schedule=cfg.lr_schedule,
            warmup_updates=cfg.warmup_updates,
            log_every=max(1, cfg.updates // 50),
            seed=seed,
            progress=cfg.progress,
        )
        return train_baseline(
            model,
            examples,
            tc,
            log_path=run / "log.jsonl",
            resume_path=run / "state.pt",
            ckpt_every=cfg.ckpt_every,
        )

    def generate(self, model, texts: Sequence[str]) -> list[np.ndarray]:
        """(T_i, 133) motions at predicted lengths; a 1-frame output is held for 2 frames.
        The next-scale rows decode with the study's guidance scale (when trained with prompt
        dropout), every other row as its ``generate`` does."""
        out: list[np.ndarray] = []
        bs = self.config.eval_batch
        kw: dict[str, Any] = {}
        objective = getattr(model, "objective", None)
        if objective is not None and objective.uncond_prob > 0:
            kw["sampling"] = Sampling(guidance=self.config.guidance)
        for s in range(0, len(texts), bs):
            for g in model.generate(list(texts[s : s + bs]), **kw):
                data = np.asarray(g.motion.data, dtype=np.float32)
                if len(data) < 2:
                    data = np.repeat(data[:1], 2, axis=0)
                if not np.all(np.isfinite(data)):
                    raise BaselineInputError(f"non-finite motion generated for {g.text!r}")
                out.append(data)
        return out

    def evaluate(self, preds: Sequence[np.ndarray]) -> dict[str, Any]:
        """Geometry and dynamics of predictions against the test split."""
        from robostar_eval import MetricJoints, dynamics_scores, geometry_scores
        from robostar_eval.text_dependence import text_dependence

        gts = [m.data for m in self.corpus.test]
        pj = [MetricJoints.from_motion(p) for p in preds]
        gj = [MetricJoints.from_motion(g) for g in gts]
        geo = geometry_scores(pj, gj).summary()
        dyn = dynamics_scores(preds, self.dynamics_reference())
        metrics = geo | dyn.summary() | self.bleu(preds, resample=True) | self.word_recall(preds)
        if len(preds) >= 2:  # own-sentence top-1 and own/other ratio (Table 1's test)
            metrics |= text_dependence(pj, gj).summary()
        metrics["length_ratio"] = float(
            np.mean([len(p) / len(g) for p, g in zip(preds, gts, strict=True)])
        )
        per_seq = {
            "dynamic_degree": dyn.per_sequence_degree.tolist(),
            "magnitude": dyn.per_sequence_magnitude.tolist(),
        }
        return {"metrics": metrics, "per_sequence": per_seq}

    def run_gt(self) -> dict[str, Any]:
        """The GT row: dynamics of the test references themselves (geometry is 0 by definition)."""
        key = result_key("gt", 0)
        row = self.store.get(key)
        if row is None:
            from robostar_eval import dynamics_scores

            gts = [m.data for m in self.corpus.test]
            dyn = dynamics_scores(gts, self.dynamics_reference())
            bleu = self.bleu(gts, resample=False)
            row = self.store.add(
                key,
                {
                    "variant": "gt",
                    "seed": 0,
                    "type": "gt",
                    "metrics": dyn.summary() | bleu | self.word_recall(gts) | {"length_ratio": 1.0},
                    "per_sequence": {
                        "dynamic_degree": dyn.per_sequence_degree.tolist(),
                        "magnitude": dyn.per_sequence_magnitude.tolist(),
                    },
                },
            )
        return row

    def run_lexicon(self) -> dict[str, Any] | None:
        """The lexicon-concatenation row: each dictionary word's sign in the written order
        (no training; words without a sign are skipped; ``None`` without a dictionary)."""
        if not self.corpus.dictionary:
            return None
        key = result_key("lexicon", 0)
        row = self.store.get(key)
        if row is None:
            from robostar_baselines.lexicon import LexiconConcatenation

            lexicon = LexiconConcatenation(self.corpus.dictionary, fingerspell=False)
            t0 = time.perf_counter()
            preds = []
            for m in self.corpus.test:
                data = np.asarray(lexicon.generate(m.text).data, dtype=np.float32)
                preds.append(data if len(data) >= 2 else np.repeat(data[:1], 2, axis=0))
            result = self.evaluate(preds)
            row = self.store.add(
                key,
                {
                    "variant": "lexicon",
                    "seed": 0,
                    "type": "lexicon",
                    "eval_s": round(time.perf_counter() - t0, 2),
                    **result,
                },
            )
        return row

    def run_variant(self, name: str, seed: int) -> dict[str, Any]:
        """Train + evaluate one (variant, seed), or return its stored row."""
        key = result_key(name, seed)
        row = self.store.get(key)
        if row is not None:
            return row
        variant = BY_NAME[name]
        run = self.out / "runs" / f"{name}_seed{seed}"
        run.mkdir(parents=True, exist_ok=True)
        model, examples = self.build(variant, seed)
        n_params = sum(p.numel() for p in model.network.parameters())
        t0 = time.perf_counter()
        curve = self.train(variant, seed, model, examples, run)
        train_s = time.perf_counter() - t0
        model.save(run / "model")
        t1 = time.perf_counter()
        preds = self.generate(model, [m.text for m in self.corpus.test])
        result = self.evaluate(preds)
        return self.store.add(
            key,
            {
                "variant": name,
                "seed": seed,
                "type": "generation",
                "config": variant.to_dict(),
                "parameters": int(n_params),
                "train_s": round(train_s, 2),
                "eval_s": round(time.perf_counter() - t1, 2),
                "checkpoint": str((run / "model").relative_to(self.out)),
                "curve": [{"step": r["step"], "loss": r["loss"]} for r in curve],
                **result,
            },
        )

    def run(self) -> dict[str, dict[str, Any]]:
        """Every (variant, seed) of the config; returns the store's rows of this setup."""
        cfg = self.config
        self.run_gt()
        self.run_lexicon()
        jobs = [(v, s) for s in cfg.seeds for v in cfg.variants]
        bar = tqdm(jobs, desc="study", unit="variant", disable=not cfg.progress)
        for name, seed in bar:
            bar.set_postfix(variant=name, seed=seed)
            self.run_variant(name, seed)
            for kind in ("fsq", "vq"):  # tokenizer rows are part of the report
                if any(BY_NAME[v].tokenizer == kind for v in cfg.variants):
                    self.tokenizer(kind, seed)
        return self.store.rows()


def _portable(path: str | Path) -> str:
    """``path`` relative to the working directory (the checkout) when it lies inside it: a
    results row names a checkpoint the way another checkout finds it, not this machine's path."""
    p = Path(path)
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)

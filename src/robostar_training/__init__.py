"""Every training loop, and what they share.

- ``generator.py``: the next-scale generator (paper appendix A.3, "Optimization details"):
  AdamW with two learning rates, accumulation, bf16 autocast on GPU, DDP,
  checkpoint / resume, validation by generation and early stopping (:class:`Trainer`);
- ``dataset.py``: motions -> tokenised pyramids (:class:`TokenizedExample`), batching;
- ``validation.py``: the generator's validation metric (DTW-JPE of ``robostar_eval``);
- ``tokenizer.py``: the part-wise FSQ tokenizer (CLI: ``scripts/train_tokenizer.py``);
- ``backtranslator.py``: the Hybrid FSQ-T5 back-translator (paper A.5);
- ``baselines.py``: the loop shared by the SOKE and progressive baselines;
- shared: ``schedule.py`` (warm-up + cosine), ``log.py`` (curves, progress bars),
  ``checkpoint.py`` (atomic resumable state), ``distributed.py`` (torchrun / DDP, gloo on
  CPU), ``provenance.py`` (run records), ``errors.py`` (one hierarchy).

One vocabulary for the four loops' configs (``GeneratorTrainConfig``, ``TokenizerTrainConfig``,
``BTTrainConfig``, ``BaselineTrainConfig``; ``tests/architecture/test_training_vocabulary.py``
keeps it): ``max_updates`` (optimizer updates in all), ``warmup_updates``, ``lr_schedule``
and ``min_lr_ratio`` (``schedule.py``), ``eval_every`` [updates] or ``eval_every_epochs``
(the epoch-based tokenizer), ``val_max`` (validation items scored), ``ckpt_every``, ``amp``
(bf16 autocast on CUDA), ``resume`` (continue from the run's own state in ``out_dir``; the
baselines' loop, which has no ``out_dir``, takes ``resume_path``), ``seed``, ``progress``.
"""

from robostar_training.dataset import (
    GeneratorBatch,
    TokenizedExample,
    collate,
    load_examples,
    save_examples,
    tokenize_motions,
)
from robostar_training.generator import GeneratorTrainConfig, Trainer, TrainError
from robostar_training.validation import (
    SamplingSearch,
    ValidationResult,
    generation_scores,
    tune_guidance,
    validate,
)

__all__ = [
    "GeneratorBatch",
    "GeneratorTrainConfig",
    "SamplingSearch",
    "TokenizedExample",
    "TrainError",
    "Trainer",
    "ValidationResult",
    "collate",
    "generation_scores",
    "load_examples",
    "save_examples",
    "tokenize_motions",
    "tune_guidance",
    "validate",
]

"""Training of the next-scale generator (paper appendix A.3, "Optimization details").

- ``dataset.py``: motions -> tokenised pyramids (:class:`TokenizedExample`), batching;
- ``trainer.py``: AdamW with two learning rates, accumulation, bf16 autocast on GPU, DDP,
  checkpoint / resume, validation by generation and early stopping (:class:`Trainer`);
- ``validation.py``: the generation metric (DTW-JPE of the evaluation package).
"""

from robostar_generator.train.dataset import (
    GeneratorBatch,
    TokenizedExample,
    collate,
    load_examples,
    save_examples,
    tokenize_motions,
)
from robostar_generator.train.trainer import GeneratorTrainConfig, Trainer, TrainError
from robostar_generator.train.validation import (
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

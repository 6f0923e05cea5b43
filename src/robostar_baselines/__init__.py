"""Baselines and the paper's ablation study (issue 7).

- :class:`SOKEGenerator` (``soke.py``): SOKE-style flat autoregression over part-wise tokens
  (three tokens per step, 0.2/0.4/0.4 weighted part embeddings, retrieval cues, EOS length);
- :class:`ProgressiveTransformer` (``progressive.py``): continuous frame regression with a
  progress counter (MSE, counter-based stopping);
- :func:`train_baseline` (``robostar_training.baselines``), :func:`load_generator`
  (``checkpoint.py``: any generator checkpoint, next-scale included);
- the study: :data:`VARIANTS` (``variants.py``), :class:`Study` / :class:`StudyConfig`
  (``study.py``), :class:`ResultsStore` (``store.py``), :func:`write_report` (``report.py``).
"""

from robostar_baselines.checkpoint import checkpoint_kind, load_generator
from robostar_baselines.errors import (
    BaselineCheckpointError,
    BaselineConfigError,
    BaselineError,
    BaselineInputError,
    StoreError,
)
from robostar_baselines.progressive import (
    ProgressiveConfig,
    ProgressiveNetwork,
    ProgressiveTransformer,
)
from robostar_baselines.report import write_report
from robostar_baselines.soke import SOKEConfig, SOKEGenerator, SOKENetwork
from robostar_baselines.store import ResultsStore, fingerprint, result_key
from robostar_baselines.study import (
    Corpus,
    ModelSize,
    Study,
    StudyConfig,
    compression_ratio,
    load_dir_corpus,
    load_synth_corpus,
)
from robostar_baselines.variants import TABLES, VARIANTS, Variant, get_variant
from robostar_training.baselines import BaselineTrainConfig, train_baseline

__all__ = [
    "TABLES",
    "VARIANTS",
    "BaselineCheckpointError",
    "BaselineConfigError",
    "BaselineError",
    "BaselineInputError",
    "BaselineTrainConfig",
    "Corpus",
    "ModelSize",
    "ProgressiveConfig",
    "ProgressiveNetwork",
    "ProgressiveTransformer",
    "ResultsStore",
    "SOKEConfig",
    "SOKEGenerator",
    "SOKENetwork",
    "StoreError",
    "Study",
    "StudyConfig",
    "Variant",
    "checkpoint_kind",
    "compression_ratio",
    "fingerprint",
    "get_variant",
    "load_dir_corpus",
    "load_generator",
    "load_synth_corpus",
    "result_key",
    "train_baseline",
    "write_report",
]

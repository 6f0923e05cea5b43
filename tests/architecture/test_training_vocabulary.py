"""The training loops speak one vocabulary: a concept has one field name in every config."""

from __future__ import annotations

import dataclasses

import pytest

from robostar_training.backtranslator import BTTrainConfig
from robostar_training.baselines import BaselineTrainConfig
from robostar_training.generator import GeneratorTrainConfig
from robostar_training.tokenizer import TokenizerTrainConfig

CONFIGS = (GeneratorTrainConfig, TokenizerTrainConfig, BTTrainConfig, BaselineTrainConfig)
# another name for a concept the vocabulary already names (robostar_training's docstring)
SYNONYMS = {
    "max_steps": "max_updates",
    "warmup_steps": "warmup_updates",
    "warmup": "warmup_updates",
    "val_every": "eval_every",
    "validate_every": "eval_every",
    "max_val": "val_max",
    "bf16": "amp",
    "fp16": "amp",
    "resume_from": "resume",
    "checkpoint_every": "ckpt_every",
}


@pytest.mark.parametrize("config", CONFIGS, ids=lambda c: c.__name__)
def test_no_config_names_a_shared_concept_otherwise(config: type) -> None:
    names = {f.name for f in dataclasses.fields(config)}
    clashes = {n: SYNONYMS[n] for n in names if n in SYNONYMS}
    assert not clashes, f"{config.__name__}: rename {clashes}"

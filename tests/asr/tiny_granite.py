"""A tiny randomly initialised Granite Speech checkpoint (same architecture, shrunken)."""

from __future__ import annotations

from pathlib import Path

WORDS = ["hello", "world", "robot", "sign", "please", "the", "a", "coffee", "water", "you"]
SPECIAL = ["<unk>", "<pad>", "<|end_of_text|>", "<|audio|>"]


def build_tiny_granite(path: Path, *, seed: int = 0) -> Path:
    """Write config, random weights and a word-level tokenizer into ``path``."""
    import torch
    from tokenizers import Tokenizer, models, pre_tokenizers
    from transformers import (
        GraniteSpeechConfig,
        GraniteSpeechForConditionalGeneration,
        PreTrainedTokenizerFast,
    )

    vocab = {t: i for i, t in enumerate([*SPECIAL, "USER:", "ASSISTANT:", *WORDS])}
    vocab.update({w: len(vocab) + i for i, w in enumerate(["can", "transcribe", "speech"])})
    tok = Tokenizer(models.WordLevel(vocab=vocab, unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Sequence(
        [pre_tokenizers.Split("<|audio|>", behavior="isolated"), pre_tokenizers.WhitespaceSplit()]
    )
    fast = PreTrainedTokenizerFast(
        tokenizer_object=tok, unk_token="<unk>", pad_token="<pad>", eos_token="<|end_of_text|>",
        additional_special_tokens=["<|audio|>"],
    )  # fmt: skip
    audio_id = vocab["<|audio|>"]
    config = GraniteSpeechConfig(
        text_config={
            "model_type": "granite", "vocab_size": len(vocab), "hidden_size": 32,
            "intermediate_size": 64, "num_hidden_layers": 1, "num_attention_heads": 2,
            "num_key_value_heads": 2, "max_position_embeddings": 2048,
            "pad_token_id": vocab["<pad>"], "eos_token_id": vocab["<|end_of_text|>"],
            "bos_token_id": vocab["<|end_of_text|>"],
        },
        encoder_config={
            "input_dim": 160, "num_layers": 2, "hidden_dim": 32, "num_heads": 2,
            "output_dim": 8, "context_size": 20, "max_pos_emb": 32, "conv_kernel_size": 3,
        },
        projector_config={
            "model_type": "blip_2_qformer", "hidden_size": 32, "num_hidden_layers": 1,
            "num_attention_heads": 2, "intermediate_size": 64, "encoder_hidden_size": 32,
            "cross_attention_frequency": 1,
        },
        audio_token_index=audio_id,
        has_lora_adapter=False,
        window_size=15,
        downsample_rate=5,
    )  # fmt: skip
    torch.manual_seed(seed)
    model = GraniteSpeechForConditionalGeneration(config)
    path.mkdir(parents=True, exist_ok=True)
    model.save_pretrained(str(path))
    fast.save_pretrained(str(path))
    return path

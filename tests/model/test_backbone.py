"""Language backbones: tiny random mT5 / T5 / Flan-T5 / mBART, the embedded MiniLM, scratch."""

from __future__ import annotations

import warnings

import pytest
import torch

from robostar_generator.model import (
    BackboneConfig,
    BackboneError,
    EncoderDecoderBackbone,
    NextScaleGenerator,
    PretrainedEncoderBackbone,
    PromptTruncatedWarning,
    build_backbone,
)
from robostar_generator.model.backbone import write_backbone_manifest
from robostar_generator.model.config import PARTS

from ._helpers import random_pyramid, tiny_config


def _tiny_hf(family: str):
    from transformers import (
        ByT5Tokenizer,
        MBartConfig,
        MBartModel,
        MT5Config,
        MT5Model,
        T5Config,
        T5Model,
    )

    t5 = dict(
        vocab_size=384,
        d_model=32,
        d_kv=8,
        d_ff=64,
        num_layers=1,
        num_decoder_layers=1,
        num_heads=4,
        dropout_rate=0.0,
        decoder_start_token_id=0,
    )
    torch.manual_seed(0)
    if family == "t5":
        model = T5Model(T5Config(**t5))
    elif family == "flan-t5":
        model = T5Model(T5Config(**t5, feed_forward_proj="gated-gelu"))
    elif family == "mt5":
        model = MT5Model(MT5Config(**t5))
    else:
        model = MBartModel(
            MBartConfig(
                vocab_size=384,
                d_model=32,
                encoder_layers=1,
                decoder_layers=1,
                encoder_attention_heads=4,
                decoder_attention_heads=4,
                encoder_ffn_dim=64,
                decoder_ffn_dim=64,
                max_position_embeddings=128,
                pad_token_id=0,
                dropout=0.0,
                attention_dropout=0.0,
            )
        )
    return EncoderDecoderBackbone(model, ByT5Tokenizer(), max_length=96)


FAMILIES = ["t5", "flan-t5", "mt5", "mbart"]


@pytest.mark.parametrize("family", FAMILIES)
def test_hf_encoder_decoder_drives_the_generator(family: str, tmp_path) -> None:
    bb = _tiny_hf(family)
    cfg = tiny_config(backbone=BackboneConfig(kind="hf", pretrained=False, max_length=96))
    net = NextScaleGenerator(cfg, bb)
    assert net.d_model == 32 and bb.hidden_size == 32
    L = torch.tensor([11, 3])
    enc = bb.encode(["hello world", "ñ 12"])
    assert enc.hidden.shape[:2] == enc.mask.shape and enc.hidden.shape[-1] == 32
    out = net(enc, random_pyramid(cfg, L), L)
    out.total.backward()
    assert torch.isfinite(out.total)
    # the HF decoder stack is the one that decodes motion, and it is trained at the backbone lr
    dec_params = {id(p) for p in net.decoder.parameters()}
    assert dec_params <= {id(p) for p in bb.pretrained_parameters()}
    net.eval()
    a, b = net.decode(enc, L, use_cache=True), net.decode(enc, L, use_cache=False)
    for x, y in zip(a, b, strict=True):
        for p in PARTS:
            assert torch.equal(x[p], y[p])
    # assets rebuild the same architecture; weights come from the state dict
    write_backbone_manifest(bb, tmp_path / "bb")
    rebuilt = NextScaleGenerator(cfg, build_backbone(cfg.backbone, assets=tmp_path / "bb"))
    rebuilt.load_state_dict(net.state_dict())
    rebuilt.eval()
    c = rebuilt.decode(rebuilt.backbone.encode(["hello world", "ñ 12"]), L)
    assert all(torch.equal(x[p], y[p]) for x, y in zip(a, c, strict=True) for p in PARTS)


def test_embedded_minilm_is_pretrained_and_encodes() -> None:
    bb = build_backbone(BackboneConfig(kind="minilm"))
    assert isinstance(bb, PretrainedEncoderBackbone) and bb.hidden_size == 384
    enc = bb.encode(["thank you very much", "good morning", "Café 2024 ☃"])
    assert enc.hidden.shape[0] == 3 and enc.hidden.shape[-1] == 384
    pooled = torch.nn.functional.normalize((enc.hidden * enc.mask[..., None]).sum(1), dim=-1)
    # a pretrained sentence encoder ranks paraphrases closer than unrelated sentences
    para = bb.encode(["thanks a lot", "the stock market fell"])
    pp = torch.nn.functional.normalize((para.hidden * para.mask[..., None]).sum(1), dim=-1)
    assert pooled[0] @ pp[0] > pooled[0] @ pp[1]


def test_long_prompts_are_truncated_with_a_warning() -> None:
    bb = build_backbone(
        BackboneConfig(
            kind="scratch", scratch_width=16, scratch_layers=1, scratch_heads=2, max_length=20
        )
    )
    with pytest.warns(PromptTruncatedWarning, match="20 tokens"):
        enc = bb.encode(["x" * 100, "short"])
    assert enc.truncated == [True, False] and enc.hidden.shape[1] == 20
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        bb.encode(["short"])


def test_bad_backbone_requests_raise(tmp_path) -> None:
    with pytest.raises(BackboneError, match=r"backbone\.path"):
        build_backbone(BackboneConfig(kind="hf"))
    with pytest.raises(BackboneError, match="does not exist"):
        build_backbone(BackboneConfig(kind="hf", path=str(tmp_path / "nope")))
    from transformers import BertConfig, BertModel, ByT5Tokenizer

    bert = BertModel(
        BertConfig(
            vocab_size=384,
            hidden_size=16,
            num_hidden_layers=1,
            num_attention_heads=2,
            intermediate_size=32,
        )
    )
    with pytest.raises(BackboneError, match="bert"):
        EncoderDecoderBackbone(bert, ByT5Tokenizer())

#!/usr/bin/env python3
"""Package trained checkpoints as the embedded default model (assets/default + MANIFEST).

    .venv/bin/python scripts/package_default.py --generator outputs/default/generator/best \
        --backtranslator outputs/default/backtranslator/best

Copies the generator checkpoint directory (and optionally the back-translator's) into
``src/robostar_generator/assets/default/``, stores floating-point weights in fp16 (they are
loaded back into fp32 parameters; the tokenizer's normalisation statistics stay fp32),
refuses a package over --max-mb, and writes MANIFEST.json (sha256 + size of every file,
which loading verifies, and the fingerprint of the training corpus, which a test compares with
the corpus the code renders today).

``--tokenizer TOK.pt`` packages another tokenizer with the generator: one that tokenizes every
clip exactly as the generator's own (the same encoders, input projections, quantizer and
normalisation, e.g. a ``train_tokenizer.py --init-from ... --decoder-only`` fine-tune of it),
so the generator's tokens keep their meaning and only the decoding to motion changes. Any other
tokenizer is refused.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import torch

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

from robostar_generator.assets import DEFAULT_DIR, verify, write_manifest  # noqa: E402


def half(obj):
    """fp32/fp64 tensors -> fp16, recursively (state dicts, payload dicts)."""
    if torch.is_tensor(obj):
        return obj.half() if obj.is_floating_point() else obj
    if isinstance(obj, dict):
        return {k: half(v) for k, v in obj.items()}
    return obj


def halve_file(path: Path, *, keep: tuple[str, ...] = ()) -> None:
    """Rewrite a torch file with fp16 floats (top-level keys in ``keep`` untouched)."""
    data = torch.load(path, map_location="cpu", weights_only=True)
    if isinstance(data, dict):
        data = {k: (v if k in keep else half(v)) for k, v in data.items()}
    else:
        data = half(data)
    torch.save(data, path)


TOKENIZING_KEYS = (".encoder.", ".proj_in.")  # state-dict keys that decide the tokens


def tokenizes_identically(a: dict, b: dict) -> list[str]:
    """What differs between two tokenizer checkpoints in what decides the tokens ([] = none).

    Compares the architecture and quantizer (config without loss settings and provenance), the
    normalisation statistics and every encoder and input-projection tensor, at fp16 (the
    precision the package stores).
    """
    loss_keys = {  # and decoder-side settings: none of them changes a token
        "hold_gate",
        "commitment_weight",
        "velocity_weight",
        "velocity_loss",
        "hold_weight",
        "hold_threshold",
        "speed_weight",
        "extra",
    }
    diffs = []
    ca, cb = (
        {k: v for k, v in c.items() if k not in loss_keys} for c in (a["config"], b["config"])
    )
    diffs += [f"config.{k}" for k in sorted(set(ca) | set(cb)) if ca.get(k) != cb.get(k)]
    for k in ("mean", "std"):
        if not torch.equal(a["normalizer"][k].float(), b["normalizer"][k].float()):
            diffs.append(f"normalizer.{k}")
    sa, sb = a["state_dict"], b["state_dict"]
    for k in sorted(set(sa) | set(sb)):
        if not any(t in k for t in TOKENIZING_KEYS):
            continue
        if k not in sa or k not in sb or not torch.equal(sa[k].half(), sb[k].half()):
            diffs.append(k)
    return diffs


def check_tokenizer(own: Path, tokenizer: Path) -> None:
    """Refuse (SystemExit, before anything is written) a ``--tokenizer`` that does not tokenize
    as the generator's own tokenizer ``own``."""
    load = lambda p: torch.load(p, map_location="cpu", weights_only=True)  # noqa: E731
    diffs = tokenizes_identically(load(own), load(tokenizer))
    if diffs:
        raise SystemExit(
            f"package_default: {tokenizer} does not tokenize as the generator's own tokenizer"
            f" ({', '.join(diffs[:6])}{' ...' if len(diffs) > 6 else ''})"
        )


def replace_tokenizer(generator: Path, tokenizer: Path) -> None:
    """Put ``tokenizer`` (checked by :func:`check_tokenizer`) in the copied generator dir in
    place of its own; the generator's provenance records the swap."""
    from robostar_generator.tokenizer.model import sha256_file

    meta_path = generator / "generator.json"
    meta = json.loads(meta_path.read_text())
    meta.setdefault("provenance", {})["tokenizer_replaced"] = {
        "trained_with_sha256": sha256_file(generator / "tokenizer.pt"),
        "packaged": str(tokenizer),
        "packaged_sha256": sha256_file(tokenizer),
        "why": "same encoders, quantizer and normalisation: identical tokens, another decoder",
    }
    meta_path.write_text(json.dumps(meta, indent=1))
    shutil.copy(tokenizer, generator / "tokenizer.pt")


def training_data(generator: Path, backtranslator: Path) -> dict:
    """The data section of the manifest: the generator's training-corpus fingerprint (checked
    against the back-translator's and the tokenizer's) and the augmentation corpora."""
    prov = json.loads((generator / "generator.json").read_text()).get("provenance", {})
    fp = prov.get("data_fingerprint")
    if not fp:
        raise SystemExit("package_default: the generator checkpoint records no data_fingerprint")
    others = {}
    tok = torch.load(generator / "tokenizer.pt", map_location="cpu", weights_only=True)
    others["tokenizer"] = ((tok.get("config") or {}).get("extra") or {}).get("data_fingerprint")
    if (backtranslator / "backtranslator.pt").is_file():
        bt = torch.load(backtranslator / "backtranslator.pt", map_location="cpu", weights_only=True)
        others["backtranslator"] = (bt.get("extra") or {}).get("data_fingerprint")
    wrong = {k: v for k, v in others.items() if v is not None and v != fp}
    if wrong:
        raise SystemExit(f"package_default: models trained on other corpora than {fp}: {wrong}")
    return {
        "fingerprint": fp,
        "recorded_by": sorted(["generator", *(k for k, v in others.items() if v == fp)]),
        "augmentation": prov.get("augment_fingerprints", {}),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--generator", type=Path, required=True, help="SignGenerator checkpoint dir")
    ap.add_argument("--backtranslator", type=Path, default=None, help="BackTranslator dir")
    ap.add_argument("--out", type=Path, default=DEFAULT_DIR)
    ap.add_argument("--max-mb", type=float, default=30.0)
    ap.add_argument("--card", type=Path, default=None, help="extra JSON to store as card.json")
    ap.add_argument(
        "--tokenizer",
        type=Path,
        help="package this tokenizer instead of the generator's own; it must tokenize"
        " identically (a decoder-only fine-tune of it)",
    )
    ap.add_argument(
        "--stamp-tokenizer-fingerprint",
        metavar="FP",
        help="record FP as the tokenizer's training-data fingerprint (for a tokenizer trained "
        "before checkpoints recorded it; only when its corpus is provably the same)",
    )
    args = ap.parse_args(argv)

    if args.tokenizer is not None:
        check_tokenizer(args.generator / "tokenizer.pt", args.tokenizer)
    if args.out.exists():
        shutil.rmtree(args.out)
    gen = args.out / "generator"
    shutil.copytree(args.generator, gen)
    for name in ("weights.pt",):
        halve_file(gen / name)
    if args.tokenizer is not None:
        replace_tokenizer(gen, args.tokenizer)
    if args.stamp_tokenizer_fingerprint:
        tok = torch.load(gen / "tokenizer.pt", map_location="cpu", weights_only=True)
        tok["config"].setdefault("extra", {})["data_fingerprint"] = args.stamp_tokenizer_fingerprint
        torch.save(tok, gen / "tokenizer.pt")
    halve_file(gen / "tokenizer.pt", keep=("normalizer", "config", "format", "extra"))
    if args.backtranslator is not None:
        bt = args.out / "backtranslator"
        shutil.copytree(args.backtranslator, bt)
        for f in bt.glob("*.pt"):
            halve_file(f)
    if args.card is not None:
        shutil.copy(args.card, args.out / "card.json")
    manifest = write_manifest(args.out, data=training_data(gen, args.out / "backtranslator"))
    mb = manifest["total_bytes"] / 2**20
    if mb > args.max_mb:
        shutil.rmtree(args.out)
        raise SystemExit(f"package_default: {mb:.1f} MB exceeds --max-mb {args.max_mb}")
    verify(args.out)
    print(
        json.dumps(
            {"out": str(args.out), "megabytes": round(mb, 2), "files": len(manifest["files"])}
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

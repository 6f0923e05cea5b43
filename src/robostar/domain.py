"""SynthSign's domain text for the speech recogniser, written once and cached.

The ASR stage knows no corpus: it builds its adapted language model from a domain text file
(:class:`robostar_asr.domain.DomainText`). This module writes SynthSign's (TRAIN sentences
of seed 0 plus the sentences of seeds 1-12 that are not held out in seed 0, and the corpus
vocabulary) into ``$ROBOSTAR_CACHE_DIR/asr/domain-<recipe>.json``, named after what
determines the text, so a later start reads the file instead of generating 38k sentences.

``python -m robostar.domain`` writes it (if needed) and prints its path.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from robostar_asr.adapted import AdaptedModel, AdaptedModelConfig, cache_dir, default_adapted_model
from robostar_asr.domain import DomainText
from robostar_data.synth import lm_text

__all__ = ["synthsign_adapted_model", "synthsign_domain", "synthsign_domain_file"]

_FORMAT = 2  # of the cached file: 2 added the names


def synthsign_domain(
    *, seed: int = 0, augment_seeds: Sequence[int] = lm_text.DEFAULT_AUGMENT_SEEDS
) -> DomainText:
    """SynthSign's LM text and vocabulary (generated: about 5 s for the default seeds)."""
    from robostar_data.synth import SynthSign

    sentences, words = lm_text.lm_sentences("train", seed=seed, augment_seeds=augment_seeds)
    provenance = {
        "corpus": "SynthSign",
        "data_fingerprint": SynthSign(seed=seed).fingerprint(),
        "augment_seeds": list(augment_seeds),
    }
    from robostar_data.synth import lexicon

    return DomainText(tuple(sentences), tuple(words), provenance, tuple(lexicon.NAMES))


def synthsign_domain_file(
    root: str | Path | None = None,
    *,
    seed: int = 0,
    augment_seeds: Sequence[int] = lm_text.DEFAULT_AUGMENT_SEEDS,
) -> Path:
    """Path of SynthSign's domain text file, written first if it is not cached yet."""
    asr_dir = Path(root or cache_dir()) / "asr"
    key = lm_text.recipe_digest(seed=seed, augment_seeds=augment_seeds, memo_dir=asr_dir)
    path = asr_dir / f"domain-v{_FORMAT}-{key}.json"
    if not path.is_file():
        synthsign_domain(seed=seed, augment_seeds=augment_seeds).save(path)
    return path


def synthsign_adapted_model(
    config: AdaptedModelConfig | None = None, root: str | Path | None = None
) -> AdaptedModel:
    """The adapted LM of SynthSign's domain text (both cached)."""
    domain = DomainText.load(synthsign_domain_file(root))
    return default_adapted_model(domain, config=config, root=root)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m robostar.domain", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--root", type=Path, default=None, help="cache root (default: the ASR cache)")
    args = ap.parse_args(argv)
    print(synthsign_domain_file(args.root))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

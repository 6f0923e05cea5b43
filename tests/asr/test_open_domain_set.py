"""The project's open-domain speech set: 26 validation + 26 held-out sentences, none from
SynthSign, each half with words the domain LM does not know."""

from __future__ import annotations

from pathlib import Path

from robostar_asr.text import normalize

SET = Path(__file__).resolve().parents[2] / "src" / "robostar_asr" / "eval_sets" / "open_domain.txt"


def test_halves_are_disjoint_and_outside_the_corpus() -> None:
    from robostar_generator.data.synth.lm_text import DEFAULT_AUGMENT_SEEDS, lm_sentences

    halves: dict[str, list[str]] = {"val": [], "test": []}
    part = "val"
    for line in SET.read_text(encoding="utf-8").splitlines():
        if line.startswith("# --- held out"):
            part = "test"
        elif line.strip() and not line.startswith("#"):
            halves[part].append(normalize(line))
    assert len(halves["val"]) == len(halves["test"]) == 26
    assert not set(halves["val"]) & set(halves["test"])
    train, vocab = lm_sentences("train", augment_seeds=DEFAULT_AUGMENT_SEEDS)
    corpus = {normalize(s) for s in train}
    for split in ("val", "test", "oov"):
        corpus |= {normalize(s) for s in lm_sentences(split)[0]}
    assert not (set(halves["val"]) | set(halves["test"])) & corpus
    for sents in halves.values():  # open domain: every half has words the domain lacks
        assert {w for s in sents for w in s.split()} - set(vocab)

"""The domain-adapted recognition model: Kneser-Ney LM + pronunciation dictionary files.

``build_adapted_model(sentences, out_dir)`` writes

- ``adapted.arpa``: interpolated Kneser-Ney trigram of the corpus sentences over the corpus
  vocabulary (closed by default; with ``open_weight`` > 0 its unigram level keeps that share
  of the mass for the ``open_vocab_size`` most probable words of the wheel's generic en-us
  LM, see ``lm``);
- ``adapted.dict``: pronunciations of every LM word (CMUdict; espeak-ng for the rest);
- ``meta.json``: the config, corpus size and which words got espeak-ng pronunciations.

``default_adapted_model(domain)`` builds it from a :class:`~robostar_asr.domain.DomainText`
(sentences and words; the speech stage knows no corpus: the app writes SynthSign's, see
``robostar.domain``) on first use into a cache directory (``$ROBOSTAR_CACHE_DIR/asr/<hash>/``,
default ``~/.cache/robostar``), keyed by a hash of the text and the config, so later calls only
read the files (about 3.2 MB ARPA + 0.1 MB dictionary for SynthSign).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from robostar_asr.domain import DomainText
from robostar_asr.exceptions import LanguageModelError
from robostar_asr.lexicon import build_dictionary, load_dictionary, write_dictionary
from robostar_asr.lm import EOS, KneserNeyLM, generic_unigrams
from robostar_asr.text import words as normalized_words

__all__ = [
    "AdaptedModel",
    "AdaptedModelConfig",
    "build_adapted_model",
    "cache_dir",
    "default_adapted_model",
    "mixed_adapted_model",
]


@dataclass(frozen=True)
class AdaptedModelConfig:
    """How the adapted LM is built."""

    order: int = 3  # n-gram order
    # unigram mass of the generic open vocabulary; 0 = closed vocabulary (the default: open
    # speech goes to the generic LM through the per-utterance choice, ``choice``; 0.05 raised
    # the in-domain WER from 0.26 to 0.28-0.29 on SynthSign val speech)
    open_weight: float = 0.0
    open_vocab_size: int = 20000  # most probable generic words kept for open speech
    voice: str = "en-us"  # espeak-ng voice for pronunciations of words missing in CMUdict


@dataclass(frozen=True)
class AdaptedModel:
    """Paths of a built adapted model."""

    lm_path: Path  # ARPA file
    dict_path: Path  # Sphinx pronunciation dictionary
    n_generated: int  # words whose pronunciation came from espeak-ng


def cache_dir() -> Path:
    """``$ROBOSTAR_CACHE_DIR`` or ``~/.cache/robostar``."""
    return Path(os.environ.get("ROBOSTAR_CACHE_DIR", Path.home() / ".cache" / "robostar"))


def build_adapted_model(
    sentences: Sequence[str],
    out_dir: str | Path,
    *,
    extra_words: Iterable[str] = (),
    config: AdaptedModelConfig | None = None,
    provenance: dict | None = None,
) -> AdaptedModel:
    """Write ``adapted.arpa``, ``adapted.dict`` and ``meta.json`` into ``out_dir``.

    ``provenance`` (e.g. the corpus' ``data_fingerprint``) is recorded in ``meta.json``.
    """
    cfg = config or AdaptedModelConfig()
    if cfg.open_vocab_size < 0:
        raise LanguageModelError(f"open_vocab_size must be >= 0, got {cfg.open_vocab_size}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    extra = list(extra_words)
    cmu = load_dictionary()
    open_uni: dict[str, float] = {}
    if cfg.open_weight > 0 and cfg.open_vocab_size > 0:
        open_uni = generic_unigrams(cmu.keys(), top_k=cfg.open_vocab_size)
    lm = KneserNeyLM.fit(
        sentences,
        order=cfg.order,
        extra_words=extra,
        open_unigrams=open_uni or None,
        open_weight=cfg.open_weight if open_uni else 0.0,
    )
    vocab = sorted(lm.vocabulary - {EOS})
    entries, generated = build_dictionary(vocab, base=cmu, voice=cfg.voice)
    lm_path = lm.write_arpa(out / "adapted.arpa")
    dict_path = out / "adapted.dict"
    write_dictionary(dict_path, entries)
    meta = {
        "config": asdict(cfg),
        "n_sentences": len(sentences),
        "n_words": len(vocab),
        "discounts": lm.discounts,
        "espeak_words": generated,
    } | dict(provenance or {})
    (out / "meta.json").write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    return AdaptedModel(lm_path, dict_path, len(generated))


def _digest(sentences: Sequence[str], extra: Sequence[str], cfg: AdaptedModelConfig) -> str:
    h = hashlib.sha256(json.dumps(asdict(cfg), sort_keys=True).encode())
    for s in sentences:
        h.update(b"\0" + " ".join(normalized_words(s)).encode())
    h.update(b"\1" + " ".join(sorted(extra)).encode())
    return h.hexdigest()[:16]


def default_adapted_model(
    domain: DomainText,
    *,
    config: AdaptedModelConfig | None = None,
    root: str | Path | None = None,
) -> AdaptedModel:
    """The cached adapted model of ``domain``: built on first use into
    ``<root or cache_dir()>/asr/<hash of the text and config>/`` (about 8 s for SynthSign's
    38k sentences), read afterwards. Concurrent builders are safe (atomic rename)."""
    cfg = config or AdaptedModelConfig()
    sentences, extra_words = list(domain.sentences), list(domain.words)
    d = Path(root or cache_dir()) / "asr" / _digest(sentences, extra_words, cfg)
    lm_path, dict_path, meta = d / "adapted.arpa", d / "adapted.dict", d / "meta.json"
    if lm_path.is_file() and dict_path.is_file() and meta.is_file():
        n = len(json.loads(meta.read_text(encoding="utf-8")).get("espeak_words", []))
        return AdaptedModel(lm_path, dict_path, n)
    d.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=d.parent))
    try:
        built = build_adapted_model(
            sentences, tmp, extra_words=extra_words, config=cfg, provenance=domain.provenance
        )
        if d.exists() and not meta.is_file():  # left incomplete by an interrupted build
            shutil.rmtree(d, ignore_errors=True)
        _install(tmp, d, (lm_path, dict_path))
        return AdaptedModel(lm_path, dict_path, built.n_generated)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _install(tmp: Path, d: Path, files: tuple[Path, ...]) -> None:
    """Move a built model folder into place atomically (a concurrent builder may win)."""
    with contextlib.suppress(OSError):  # another builder won the race: use theirs
        tmp.rename(d)
    if not all(f.is_file() for f in files):
        raise LanguageModelError(f"could not install the language model into {str(d)!r}")


def mixed_adapted_model(
    domain: DomainText,
    generic_lm: str | Path,
    *,
    weight: float = 0.5,
    config: AdaptedModelConfig | None = None,
    root: str | Path | None = None,
) -> AdaptedModel:
    """The domain LM linearly interpolated with a generic ARPA LM (``robostar_asr.mix``):
    open vocabulary (every generic word plus every domain word), ``weight`` on the domain.

    Built on first use next to the domain model (``mixed-<hash>/``: ``mixed.arpa`` and a
    dictionary of the domain's pronunciations plus CMUdict), keyed by the domain model, the
    generic file (path, size, modification time) and the weight.

    Raises:
        LanguageModelError: a missing or malformed ARPA file, a weight outside (0, 1).
    """
    from robostar_asr.mix import mix, read_arpa

    generic = Path(generic_lm)
    if not generic.is_file():
        raise LanguageModelError(f"generic ARPA LM {str(generic)!r} does not exist")
    base = default_adapted_model(domain, config=config, root=root)
    st = generic.stat()
    h = hashlib.sha256(
        json.dumps(
            [
                base.lm_path.parent.name,
                str(generic.resolve()),
                st.st_size,
                st.st_mtime_ns,
                round(float(weight), 6),
            ]
        ).encode()
    )
    d = base.lm_path.parent.parent / f"mixed-{h.hexdigest()[:16]}"
    lm_path, dict_path = d / "mixed.arpa", d / "mixed.dict"
    if lm_path.is_file() and dict_path.is_file():
        return AdaptedModel(lm_path, dict_path, base.n_generated)
    model = mix(read_arpa(base.lm_path), read_arpa(generic), weight)
    tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=d.parent))
    try:
        model.write(tmp / "mixed.arpa")
        entries = dict(load_dictionary())
        entries.update(load_dictionary(base.dict_path))  # the domain's pronunciations win
        write_dictionary(tmp / "mixed.dict", entries)
        _install(tmp, d, (lm_path, dict_path))
        return AdaptedModel(lm_path, dict_path, base.n_generated)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)

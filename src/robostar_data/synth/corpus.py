"""SynthSign: a deterministic, seeded sentence-level sign corpus with ground truth.

``SynthSign(seed=0, n_sentences=3000)`` builds (cheaply, no motion yet):

* the lexicon (:mod:`lexicon`, 539 words) and its sign inventory (:mod:`inventory`,
  fixed by ``lexicon_seed`` so corpora with different seeds share one sign language);
* ``n_sentences`` distinct sentences (distinct English text *and* distinct gloss) from the
  grammar (:mod:`grammar`), split into train / val / test so that every val/test sentence
  is an unseen combination of words seen in training;
* an out-of-vocabulary split ``oov``: ``n_oov`` sentences each containing at least one
  held-out word (about 4 % of the content words never appear in train/val/test) or a
  held-out name (fingerspelled);

and renders motion on demand (``split(name)``, cached in memory), one rendering per
sentence with a signer drawn from ``SeedSequence([seed, split, index])``, so the corpus is
reproducible item by item. ``dictionary()`` gives ``instances_per_word`` isolated
renderings of every lexicon word (different signers).
"""

from __future__ import annotations

import functools
import json
import os
import zipfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from robostar_core.motion import Motion, layout
from robostar_data.errors import (
    CorpusConfigError,
    CorruptFileError,
    UnknownSplitError,
    UnknownWordError,
)
from robostar_data.synth import grammar as grammar_module
from robostar_data.synth import lexicon as lx
from robostar_data.synth import phonology as ph
from robostar_data.synth.alphabet_fit import FingerspellingAlphabet, default_alphabet
from robostar_data.synth.grammar import Grammar, Sentence, gloss_string
from robostar_data.synth.inventory import FIXED_SIGNS, build_inventory, draw_distinct
from robostar_data.synth.render import (
    Segment,
    Signer,
    fingerspell_segment,
    rest_segment,
    segment_to_motion_array,
    sentence_head_and_face,
    sign_segment,
    solve_batched,
    transition,
    with_signer,
)

SPLITS = ("train", "val", "test", "oov")
_SPLIT_ID = {s: i for i, s in enumerate(SPLITS)}
_CONTENT = ("person", "animal", "food", "object", "place", "verb_t", "verb_i", "adjective")
# words some grammar templates are built on: never held out (the template would vanish)
_TEMPLATE_WORDS = frozenset(
    {"have", "like", "want", "need", "love", "hate", "prefer", "friend", "deaf", "hearing"}
    | set(grammar_module._MOTION_VERBS)
    | set(grammar_module._PLACE_VERBS)
)
CACHE_VERSION = 6
"""Bump when the renderer changes the motion of an unchanged corpus (invalidates npz caches)."""


def sign_features(signs: list[ph.Sign], *, fps: float, n_frames: int = 16) -> np.ndarray:
    """(W, n_frames, 42, 3) both hands' 21 keypoints [m] of each canonical sign.

    The sign segment alone (no rest, no transitions) is rendered with
    :meth:`Signer.canonical` and linearly resampled to ``n_frames`` frames.
    """
    from robostar_core.motion.fk import BuiltinSkeleton

    sk = BuiltinSkeleton()
    signer = Signer.canonical()
    segs = [
        with_signer(sign_segment(sign, signer, np.random.default_rng(0), fps=fps), signer)
        for sign in signs
    ]
    feats = []
    for data in solve_batched(segs):
        fk = sk.forward(data)
        kp = np.concatenate([fk.hand_keypoints("left"), fk.hand_keypoints("right")], axis=1)
        t = np.linspace(0, kp.shape[0] - 1, n_frames)
        i0 = np.floor(t).astype(int)
        i1 = np.minimum(i0 + 1, kp.shape[0] - 1)
        a = (t - i0)[:, None, None]
        feats.append((1 - a) * kp[i0] + a * kp[i1])
    return np.stack(feats).astype(np.float32)


def rms_distances(features: np.ndarray, other: np.ndarray | None = None) -> np.ndarray:
    """RMS point distance [m] between (W, ..., 3) feature sets -> (W, W') (self: diag = inf).

    Root mean square over all frames and keypoints of the point-to-point distance.
    """
    f = features.reshape(features.shape[0], -1).astype(np.float64)
    g = f if other is None else other.reshape(other.shape[0], -1).astype(np.float64)
    d2 = (f * f).sum(1)[:, None] + (g * g).sum(1)[None, :] - 2 * f @ g.T
    D = np.sqrt(np.maximum(d2, 0.0) / (f.shape[1] // 3)).astype(np.float32)
    if other is None:
        np.fill_diagonal(D, np.inf)
    return D


MIN_SIGN_DISTANCE = 0.03
"""[m] smallest RMS hand-keypoint distance between the canonical signs of two words."""


@functools.cache
def distinct_inventory(
    words: tuple[str, ...], *, seed: int, fps: float, min_distance: float = MIN_SIGN_DISTANCE
) -> dict[str, ph.Sign]:
    """:func:`inventory.build_inventory`, then re-draw signs closer than ``min_distance``.

    Words are visited in lexicon order; a word whose canonical sign lies within
    ``min_distance`` of an earlier word's is re-drawn (up to 40 rounds). Cached per process.

    Raises:
        RuntimeError: when the inventory cannot be made distinct.
    """
    signs = build_inventory(words, seed=seed)
    feats = sign_features([signs[w] for w in words], fps=fps)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0xD157]))
    for _ in range(40):
        D = rms_distances(feats)
        close = [i for i in range(1, len(words)) if D[i, :i].min() < min_distance]
        close = [i for i in close if words[i] not in FIXED_SIGNS]
        if not close:
            return signs
        keys = [signs[w].key() for w in words]
        for i in close:
            signs[words[i]] = draw_distinct(words[i], rng, keys[:i] + keys[i + 1 :])
            keys[i] = signs[words[i]].key()
        feats[close] = sign_features([signs[words[i]] for i in close], fps=fps)
    raise RuntimeError(f"could not separate the signs of {[words[i] for i in close]}")


SHIPPED_INVENTORY = Path(__file__).parent / "assets" / "inventory_seed0.json"
""":func:`distinct_inventory` for the lexicon, ``seed=0`` and 24 fps, shipped so that building a
corpus does not re-render every sign (``python -m robostar_data.synth.build_assets``
rewrites it; a test checks it equals a fresh computation)."""


def sign_inventory(words: tuple[str, ...], *, seed: int, fps: float) -> dict[str, ph.Sign]:
    """The distinct sign inventory: the shipped one when it applies, else computed."""
    if seed == 0 and fps == layout.DEFAULT_FPS and SHIPPED_INVENTORY.exists():
        shipped = json.loads(SHIPPED_INVENTORY.read_text())
        if tuple(shipped["words"]) == words:
            signs = {}
            for d in shipped["signs"]:
                change = tuple(d.pop("change")) if d.get("change") else None
                d.pop("change", None)
                signs[d["word"]] = ph.Sign(**d, change=change)  # type: ignore[arg-type]
            return signs
    return dict(distinct_inventory(words, seed=seed, fps=fps))


def write_shipped_inventory(path: Path = SHIPPED_INVENTORY) -> Path:
    """Recompute the seed-0 inventory of the current lexicon and write it to ``path``."""
    import dataclasses

    words = lx.all_words()
    signs = distinct_inventory(words, seed=0, fps=layout.DEFAULT_FPS)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {"words": list(words), "signs": [dataclasses.asdict(signs[w]) for w in words]}
    path.write_text(json.dumps(payload, indent=0))
    return path


class SynthSign:
    """The embedded corpus (see the module docstring).

    Args:
        seed: corpus seed (sentences, splits, held-out words, signers).
        n_sentences: distinct in-vocabulary sentences (train + val + test).
        n_oov: sentences of the out-of-vocabulary split.
        val_fraction, test_fraction: shares of ``n_sentences`` (upper bounds: only sentences
            whose every word stays in training can be held out, so very small corpora, below
            a few hundred sentences, get fewer val/test sentences, possibly none).
        oov_word_fraction: share of content words held out of train/val/test.
        instances_per_word: isolated renderings per word in :meth:`dictionary`.
        fps: frame rate of the rendered motion [frames/s].
        lexicon_seed: seed of the word -> sign assignment.
        alphabet: fingerspelling poses (default: fitted from the installed lexicon).
        max_seconds: sentences whose estimated duration for an average signer exceeds this
            are not used [s] (renderings vary by about +-20 % around the estimate).
    """

    def __init__(
        self,
        seed: int = 0,
        *,
        n_sentences: int = 3000,
        n_oov: int = 100,
        val_fraction: float = 0.08,
        test_fraction: float = 0.08,
        oov_word_fraction: float = 0.04,
        instances_per_word: int = 4,
        fps: float = layout.DEFAULT_FPS,
        lexicon_seed: int = 0,
        alphabet: FingerspellingAlphabet | None = None,
        max_seconds: float = 11.0,
    ) -> None:
        if n_sentences < 10:
            raise CorpusConfigError(f"n_sentences must be >= 10, got {n_sentences}")
        if n_oov < 0 or instances_per_word < 1:
            raise CorpusConfigError(
                f"need n_oov >= 0 and instances_per_word >= 1, got {n_oov}, {instances_per_word}"
            )
        if min(val_fraction, test_fraction) < 0 or val_fraction + test_fraction >= 0.5:
            raise CorpusConfigError(
                f"val/test fractions must be >= 0, sum < 0.5; got {val_fraction}, {test_fraction}"
            )
        if not 0 < oov_word_fraction < 0.5:
            raise CorpusConfigError(
                f"oov_word_fraction must be in (0, 0.5), got {oov_word_fraction}"
            )
        self.seed = int(seed)
        self.fps = float(fps)
        self.instances_per_word = int(instances_per_word)
        self._alphabet = alphabet
        self.max_seconds = float(max_seconds)
        self.lexicon: list[str] = list(lx.all_words())
        self.signs: dict[str, ph.Sign] = sign_inventory(
            tuple(self.lexicon), seed=lexicon_seed, fps=self.fps
        )
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, 0x5E17]))
        content = [w for c in _CONTENT for w in lx.CATEGORIES[c] if w not in _TEMPLATE_WORDS]
        n_hold = max(1, round(oov_word_fraction * len(content)))
        self.oov_words: list[str] = sorted(rng.choice(content, size=n_hold, replace=False).tolist())
        names = list(lx.NAMES)
        rng.shuffle(names)
        self.oov_names: list[str] = sorted(names[: max(1, len(names) // 5)])
        in_names = tuple(sorted(set(names) - set(self.oov_names)))
        allowed = set(self.lexicon) - set(self.oov_words)
        self._sentences = self._make_splits(
            rng, allowed, in_names, n_sentences, n_oov, val_fraction, test_fraction
        )
        self._motions: dict[str, list[Motion]] = {}

    # --- sentences ------------------------------------------------------------------------
    def _make_splits(self, rng, allowed, in_names, n, n_oov, val_f, test_f):
        grammar = Grammar(rng, allowed=allowed, names=in_names)
        texts: set[str] = set()
        glosses: set[tuple[str, ...]] = set()
        pool: list[Sentence] = []
        tries = 0
        while len(pool) < n:
            tries += 1
            if tries > 200 * n:
                raise RuntimeError(f"grammar produced only {len(pool)} distinct sentences")
            s = grammar.sample()
            key = tuple(s.gloss)
            if (
                s.text in texts
                or key in glosses
                or self.estimate_duration(s.gloss) > self.max_seconds
            ):
                continue
            texts.add(s.text)
            glosses.add(key)
            pool.append(s)
        # held-out sentences must be unseen combinations of words seen in training: a
        # sentence may leave the training pool only while each of its words stays in it
        from collections import Counter

        counts = Counter(g for x in pool for g in set(x.gloss))
        n_val, n_test = round(val_f * n), round(test_f * n)
        held: list[Sentence] = []
        train = []
        for i in rng.permutation(len(pool)):
            x = pool[i]
            if len(held) < n_val + n_test and all(counts[g] >= 2 for g in set(x.gloss)):
                held.append(x)
                for g in set(x.gloss):
                    counts[g] -= 1
            else:
                train.append(x)
        val, test = held[:n_val], held[n_val:]
        oov_grammar = Grammar(rng, allowed=None, names=tuple(self.oov_names) + in_names)
        held = set(self.oov_words) | {f"fs-{n}" for n in self.oov_names}
        oov: list[Sentence] = []
        tries = 0
        while len(oov) < n_oov and tries < 500 * max(1, n_oov):
            tries += 1
            s = oov_grammar.sample()
            if not (set(s.gloss) & held) or s.text in texts:
                continue
            if self.estimate_duration(s.gloss) > self.max_seconds:
                continue
            texts.add(s.text)
            oov.append(s)
        return {"train": train, "val": val, "test": test, "oov": oov}

    def estimate_duration(self, gloss: list[str]) -> float:
        """Expected rendered duration of a gloss sequence for an average signer [s]."""
        total = 0.8  # rest in/out
        for g in gloss:
            if g.startswith("fs-"):
                total += 0.36 * len(g[3:]) + 0.25
            else:
                total += ph.MOVEMENTS[ph.MOVEMENT_INDEX[self.signs[g].movement]].duration + 0.42
        return total

    def _check_split(self, name: str) -> None:
        if name not in SPLITS:
            raise UnknownSplitError(f"unknown split {name!r}; expected one of {list(SPLITS)}")

    def sentence_objects(self, split: str) -> list[Sentence]:
        """The :class:`grammar.Sentence` objects (words, gloss, marker) of a split."""
        self._check_split(split)
        return list(self._sentences[split])

    def sentences(self, split: str) -> list[str]:
        """English sentences of a split, in corpus order."""
        return [s.text for s in self.sentence_objects(split)]

    def glosses(self, split: str) -> list[str]:
        """Gloss lines of a split (``TOMORROW WE GO SCHOOL``; names ``FS-ANNA``)."""
        return [gloss_string(s.gloss) for s in self.sentence_objects(split)]

    # --- motion ---------------------------------------------------------------------------
    @property
    def alphabet(self) -> FingerspellingAlphabet:
        """Fingerspelling poses used for names."""
        if self._alphabet is None:
            self._alphabet = default_alphabet()
        return self._alphabet

    def _gloss_segment(self, g: str, signer: Signer, rng: np.random.Generator) -> Segment:
        if g.startswith("fs-"):
            word = g[3:].upper()
            bad = [c for c in word if c not in self.alphabet.poses]
            if bad or not word:
                raise UnknownWordError(f"cannot fingerspell {g!r}: letters {bad} have no pose")
            return fingerspell_segment(
                [self.alphabet.poses[c] for c in word], signer, rng, fps=self.fps
            )
        if g not in self.signs:
            raise UnknownWordError(f"word {g!r} is not in the SynthSign lexicon (use 'fs-{g}')")
        return sign_segment(self.signs[g], signer, rng, fps=self.fps)

    def timeline(
        self,
        gloss: Iterable[str],
        *,
        signer: Signer | None = None,
        rng: np.random.Generator | None = None,
        marker: str = "",
        neg_index: int = -1,
    ) -> Segment:
        """Per-frame hand/face states of a gloss sequence (before IK); see :meth:`render_gloss`."""
        rng = rng if rng is not None else np.random.default_rng(0)
        signer = signer if signer is not None else Signer.canonical()
        rest_in = rest_segment(int(rng.integers(5, 10)), signer)
        parts = [rest_in]
        bounds = []
        t = rest_in.n
        prev = rest_in
        for g in gloss:
            seg = self._gloss_segment(g, signer, rng)
            tr = transition(prev, seg, signer, fps=self.fps)
            parts += [tr, seg]
            t += tr.n
            bounds.append((t, t + seg.n))
            t += seg.n
            prev = seg
        rest_out = rest_segment(int(rng.integers(5, 10)), signer)
        parts += [transition(prev, rest_out, signer, fps=self.fps), rest_out]
        full = Segment.concat(parts)
        neg_span = bounds[neg_index] if marker == "neg" and 0 <= neg_index < len(bounds) else None
        sentence_head_and_face(
            full, marker=marker, bounds=bounds, neg_span=neg_span, signer=signer, fps=self.fps
        )
        return with_signer(full, signer)

    def render_gloss(
        self,
        gloss: Iterable[str],
        *,
        signer: Signer | None = None,
        rng: np.random.Generator | None = None,
        marker: str = "",
        neg_index: int = -1,
    ) -> np.ndarray:
        """Render gloss tokens (lexicon words or ``fs-<word>``) -> (T, 133) float32.

        Args:
            gloss: tokens; rest pose before and after, transitions in between.
            signer: variation (default :meth:`Signer.canonical`).
            rng: per-sign jitter and rest lengths (default seed 0).
            marker: sentence non-manual "", "wh", "yn" or "neg".
            neg_index: gloss index of NOT for "neg".
        Raises:
            UnknownWordError: a token is neither a lexicon word nor spellable.
        """
        seg = self.timeline(gloss, signer=signer, rng=rng, marker=marker, neg_index=neg_index)
        return segment_to_motion_array(seg)

    def _item_timeline(self, split: str, i: int) -> Segment:
        s = self._sentences[split][i]
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, _SPLIT_ID[split], i]))
        signer = Signer.sample(rng)
        return self.timeline(
            s.gloss, signer=signer, rng=rng, marker=s.marker, neg_index=s.neg_index
        )

    def split(self, name: str, *, progress: bool = False) -> list[Motion]:
        """Rendered motions of a split (``Motion.text`` = English sentence), cached."""
        self._check_split(name)
        if name not in self._motions:
            idx: Iterable[int] = range(len(self._sentences[name]))
            if progress:
                from tqdm import tqdm

                idx = tqdm(idx, desc=f"render {name}", unit="sent")
            sents = self._sentences[name]
            items = [(self._item_timeline(name, i), i) for i in idx]
            datas = solve_batched([seg for seg, _ in items])
            self._motions[name] = [
                Motion(d, fps=self.fps, text=sents[i].text, name=f"synth_{name}_{i:05d}")
                for d, (_, i) in zip(datas, items, strict=True)
            ]
        return self._motions[name]

    def dictionary(self, words: Iterable[str] | None = None) -> dict[str, list[Motion]]:
        """Isolated-sign dictionary: word -> ``instances_per_word`` renderings (signers vary).

        ``Motion.text`` is the word's written form, ``Motion.name`` ``dict_<word>_<k>``.
        """
        words = list(self.lexicon if words is None else words)
        segs = []
        for w in words:
            if w not in self.signs:
                raise UnknownWordError(f"word {w!r} is not in the SynthSign lexicon")
            wid = self.lexicon.index(w)
            for k in range(self.instances_per_word):
                rng = np.random.default_rng(np.random.SeedSequence([self.seed, 99, wid, k]))
                segs.append(self.timeline([w], signer=Signer.sample(rng), rng=rng))
        datas = iter(solve_batched(segs))
        return {
            w: [
                Motion(next(datas), fps=self.fps, text=lx.surface(w), name=f"dict_{w}_{k}")
                for k in range(self.instances_per_word)
            ]
            for w in words
        }

    def sign_features(
        self, words: Iterable[str] | None = None, *, n_frames: int = 16
    ) -> np.ndarray:
        """(W, n_frames, 42, 3) both hands' keypoints [m] of each word's canonical sign."""
        words = list(self.lexicon if words is None else words)
        return sign_features([self.signs[w] for w in words], fps=self.fps, n_frames=n_frames)

    def sign_distances(self, words: Iterable[str] | None = None) -> np.ndarray:
        """(W, W) RMS keypoint distance between canonical signs [m] (diagonal = inf)."""
        return rms_distances(self.sign_features(words))

    def fingerprint(self) -> str:
        """Content fingerprint of this corpus (``robostar_data.fingerprint``):
        trained artefacts record it, and a test checks the embedded default against it."""
        from robostar_data.fingerprint import synthsign_fingerprint

        return synthsign_fingerprint(self)

    # --- statistics and cache ---------------------------------------------------------------
    def stats(self) -> dict[str, object]:
        """Corpus statistics of the rendered splits (renders what is not cached yet)."""
        out: dict[str, object] = {
            "lexicon_size": len(self.lexicon),
            "handshapes": len(ph.HANDSHAPES),
            "locations": len(ph.LOCATIONS),
            "movements": len(ph.MOVEMENTS),
            "orientations": len(ph.ORIENTATIONS),
            "oov_words": len(self.oov_words),
            "oov_names": len(self.oov_names),
        }
        for name in SPLITS:
            lens = np.array([m.duration for m in self.split(name)])
            out[name] = {
                "sentences": len(lens),
                "frames": int(sum(m.n_frames for m in self.split(name))),
                "seconds_mean": float(lens.mean()) if len(lens) else 0.0,
                "seconds_p5_p50_p95": [float(v) for v in np.percentile(lens, [5, 50, 95])]
                if len(lens)
                else [],
                "seconds_min_max": [float(lens.min()), float(lens.max())] if len(lens) else [],
            }
        return out

    def _config(self) -> dict[str, object]:
        import dataclasses
        import hashlib

        signs = json.dumps([dataclasses.asdict(self.signs[w]) for w in self.lexicon])
        return {
            "version": CACHE_VERSION,
            "signs_sha1": hashlib.sha1(signs.encode()).hexdigest(),
            "seed": self.seed,
            "fps": self.fps,
            "sentences": {s: [x.text for x in self._sentences[s]] for s in SPLITS},
        }

    def save_cache(self, path: str | Path, *, progress: bool = False) -> Path:
        """Write every split's motion to one ``.npz`` (frames concatenated + offsets)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, np.ndarray] = {"config": np.array(json.dumps(self._config()))}
        for s in SPLITS:
            ms = self.split(s, progress=progress)
            arrays[f"{s}_data"] = (
                np.concatenate([m.data for m in ms]) if ms else np.zeros((0, 133), np.float32)
            )
            arrays[f"{s}_lengths"] = np.array([m.n_frames for m in ms], dtype=np.int64)
        # write to a private temp file, then rename: a reader never sees a half-written cache
        tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npz")
        try:
            np.savez(tmp, **arrays)
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
        return path

    def load_cache(self, path: str | Path) -> bool:
        """Fill the motion cache from ``path`` if it matches this corpus; returns success.

        Raises:
            CorruptFileError: the file exists but cannot be read.
        """
        path = Path(path)
        if not path.exists():
            return False
        try:
            with np.load(path) as f:
                if json.loads(str(f["config"])) != json.loads(json.dumps(self._config())):
                    return False
                for s in SPLITS:
                    data, lengths = f[f"{s}_data"], f[f"{s}_lengths"]
                    cuts = np.cumsum(lengths)[:-1]
                    chunks = np.split(data, cuts) if len(lengths) else []
                    self._motions[s] = [
                        Motion(c, fps=self.fps, text=x.text, name=f"synth_{s}_{i:05d}")
                        for i, (c, x) in enumerate(zip(chunks, self._sentences[s], strict=True))
                    ]
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise CorruptFileError(f"cannot read SynthSign cache {path}: {exc}") from None
        return True

    @classmethod
    def cached(
        cls, cache_dir: str | Path, seed: int = 0, *, progress: bool = False, **kwargs: object
    ) -> SynthSign:
        """A corpus whose motion is loaded from / saved to ``cache_dir`` (npz, keyed by config)."""
        corpus = cls(seed, **kwargs)  # type: ignore[arg-type]
        cfg = json.dumps(corpus._config(), sort_keys=True)
        import hashlib

        key = hashlib.sha1(cfg.encode()).hexdigest()[:12]
        path = Path(cache_dir) / f"synthsign_{seed}_{key}.npz"
        try:
            hit = corpus.load_cache(path)
        except CorruptFileError:
            hit = False  # a damaged cache is rebuilt (and replaced atomically)
        if not hit:
            corpus.save_cache(path, progress=progress)
        return corpus

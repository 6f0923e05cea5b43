"""Speaker adaptation of pocketsphinx's acoustic model from transcribed speech (MAP or MLLR).

pocketsphinx's en-us acoustic model was trained on human speech; a voice far from it (a
speech synthesiser, an accent, a cheap microphone) loses whole phones. espeak-ng, for one,
says a word-initial /k/ as 55 ms of digital silence and a short burst that the wheel's model
decodes as silence ("cool" -> "to walk", "cat" -> "you"). The standard remedy is adapting the
model to the speaker with a few minutes of their transcribed speech, as CMU Sphinx documents
("Adapting the default acoustic model"): Baum-Welch statistics of the speech against the
model (sphinxtrain's ``bw``), then either

- ``map``: maximum a posteriori re-estimation of every Gaussian, mixture weight and
  transition that the speech touches (``map_adapt``; needs some minutes of speech), or
- ``mllr``: one global linear transform of the Gaussian means (``mllr_solve``; works with
  less than a minute, changes less).

The wheel ships its mixture weights only as pocketsphinx's quantised ``sendump``;
``read_sendump`` expands them for ``bw``. ``adapt_acoustic_model`` writes a complete model
directory (``PocketsphinxRecognizer(hmm_path=DIR)``, node parameter ``hmm``) with an
``adaptation.json`` saying what it was adapted on.

Tools (Debian packages): ``sphinx_fe`` (sphinxbase-utils), ``pocketsphinx_mdef_convert``
(pocketsphinx), ``bw`` / ``map_adapt`` / ``mllr_solve`` (sphinxtrain, in
``/usr/lib/sphinxtrain``); ``scripts/setup_env.py`` installs them.
"""

from __future__ import annotations

import datetime as dt
import json
import os
import shutil
import struct
import subprocess
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robostar_asr.audio import SAMPLE_RATE, float_to_int16, load_audio
from robostar_asr.exceptions import AsrError, BackendUnavailableError, CheckpointError
from robostar_asr.lexicon import cmudict_path, load_dictionary
from robostar_asr.text import normalize

__all__ = [
    "METHODS",
    "AdaptationError",
    "adapt_acoustic_model",
    "missing_tools",
    "read_s3_array",
    "read_sendump",
    "wheel_acoustic_model",
    "write_s3_array",
]

METHODS = ("map", "mllr")
SPHINXTRAIN = Path("/usr/lib/sphinxtrain")
_TOOLS = {  # tool -> Debian package
    "sphinx_fe": "sphinxbase-utils",
    "pocketsphinx_mdef_convert": "pocketsphinx",
    "bw": "sphinxtrain",
    "map_adapt": "sphinxtrain",
    "mllr_solve": "sphinxtrain",
}
_BYTE_ORDER = 0x11223344
_MODEL_FILES = ("means", "variances", "mixture_weights", "transition_matrices")
# what an adapted model directory adds beside the model: not inherited by a model adapted from it
_NOT_MODEL = shutil.ignore_patterns(
    "choice_model.json", "mllr_matrix", "adaptation.json", "adapt.log", "mdef.txt"
)


class AdaptationError(AsrError, ValueError):
    """Adaptation speech or transcripts that cannot be used (no words, unknown words...)."""


def wheel_acoustic_model() -> Path:
    """The pocketsphinx wheel's en-us acoustic model directory."""
    import pocketsphinx

    return Path(pocketsphinx.__file__).parent / "model" / "en-us" / "en-us"


def _tool(name: str) -> str | None:
    if (SPHINXTRAIN / name).is_file():
        return str(SPHINXTRAIN / name)
    return shutil.which(name)


def missing_tools() -> dict[str, str]:
    """The adaptation tools that are not installed: tool -> Debian package."""
    return {t: pkg for t, pkg in _TOOLS.items() if _tool(t) is None}


# --- Sphinx binary parameter files --------------------------------------------------------
def _checksum(words: np.ndarray) -> int:
    """sphinxbase's running checksum over the 32-bit words after the byte-order mark."""
    c = 0
    for v in words.tolist():
        c = ((((c << 20) | (c >> 12)) & 0xFFFFFFFF) + v) & 0xFFFFFFFF
    return c


def write_s3_array(path: str | Path, array: np.ndarray) -> Path:
    """Write a 3-D float array as a Sphinx-III parameter file (mixture weights layout:
    ``d1 d2 d3 n`` then float32 data, little endian, with its checksum)."""
    a = np.ascontiguousarray(array, dtype="<f4")
    if a.ndim != 3:
        raise ValueError(f"write_s3_array takes a 3-D array, got shape {a.shape}")
    head = b"s3\nversion 1.0\nchksum0 yes\n"
    pad = (len(head) + len(b"endhdr\n")) & 3
    head += b" " * (4 - pad if pad else 0) + b"endhdr\n"
    body = struct.pack("<IIII", *a.shape, a.size) + a.tobytes()
    words = np.frombuffer(body, "<u4")
    path = Path(path)
    path.write_bytes(
        head + struct.pack("<i", _BYTE_ORDER) + body + struct.pack("<I", _checksum(words))
    )
    return path


def read_s3_array(path: str | Path) -> np.ndarray:
    """Read a 3-D Sphinx-III parameter file written like ``write_s3_array`` (checked)."""
    raw = Path(path).read_bytes()
    end = raw.find(b"endhdr\n")
    if not raw.startswith(b"s3\n") or end < 0:
        raise CheckpointError(f"{str(path)!r} is not a Sphinx-III parameter file")
    start = end + len(b"endhdr\n")
    if struct.unpack("<i", raw[start : start + 4])[0] != _BYTE_ORDER:
        raise CheckpointError(f"{str(path)!r}: not little endian")
    d1, d2, d3, n = struct.unpack("<IIII", raw[start + 4 : start + 20])
    body = raw[start + 4 : start + 20 + 4 * n]
    if n != d1 * d2 * d3 or len(body) != 16 + 4 * n:
        raise CheckpointError(f"{str(path)!r}: truncated or inconsistent ({d1}x{d2}x{d3})")
    if b"chksum0 yes" in raw[:end]:
        stored = struct.unpack("<I", raw[start + 20 + 4 * n : start + 24 + 4 * n])[0]
        if stored != _checksum(np.frombuffer(body, "<u4")):
            raise CheckpointError(f"{str(path)!r}: checksum mismatch")
    return np.frombuffer(body[16:], "<f4").reshape(d1, d2, d3).astype(np.float64)


def read_sendump(path: str | Path) -> np.ndarray:
    """pocketsphinx's quantised mixture weights -> (n_senone, n_stream, n_density) probabilities.

    The file: length-prefixed strings (a title, then ``key value`` lines up to an empty
    string), for un-clustered weights the model count (densities) and mixture count
    (senones), then per stream and density one byte per senone holding ``-log_1.0001(w)``
    shifted right by ``mixw_shift``.
    """
    raw = memoryview(Path(path).read_bytes())
    pos, fmt = 0, "<I"

    def uint() -> int:
        nonlocal pos, fmt
        (v,) = struct.unpack_from(fmt, raw, pos)
        if v > 65536 and fmt == "<I":  # the other byte order
            fmt = ">I"
            (v,) = struct.unpack_from(fmt, raw, pos)
        pos += 4
        return v

    def string() -> str | None:
        nonlocal pos
        n = uint()
        if n == 0:
            return None
        s = bytes(raw[pos : pos + n - 1]).decode("ascii", "replace")
        pos += n
        return s

    try:
        string()  # title
        header: dict[str, str] = {}
        while (line := string()) is not None:
            key, _, value = line.partition(" ")
            header[key] = value.strip()
        n_stream = int(header.get("feature_count", "0").split()[0] or 0)
        shift = int(header.get("mixw_shift", "10").split()[0])
        if int(header.get("cluster_count", "0").split()[0] or 0) != 0:
            raise CheckpointError(f"{str(path)!r}: clustered sendump files are not supported")
        n_density, n_senone = uint(), uint()
        size = n_stream * n_density * n_senone
        q = np.frombuffer(raw[pos : pos + size], np.uint8)
        if n_stream <= 0 or q.size != size:
            raise CheckpointError(f"{str(path)!r}: truncated sendump ({q.size} of {size} bytes)")
    except (struct.error, ValueError) as exc:
        raise CheckpointError(f"{str(path)!r} is not a sendump file: {exc}") from None
    q = q.reshape(n_stream, n_density, n_senone).astype(np.int64) << shift
    return np.power(1.0001, -q.astype(np.float64)).transpose(2, 0, 1)


# --- adaptation ---------------------------------------------------------------------------
def _run(cmd: list[str], log: Path) -> None:
    with log.open("a") as fh:
        fh.write("$ " + " ".join(cmd) + "\n")
        fh.flush()
        proc = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT, check=False)
    if proc.returncode != 0:
        tail = log.read_text(errors="replace").splitlines()[-12:]
        raise AdaptationError(
            f"{Path(cmd[0]).name} failed (exit {proc.returncode}); log {log}:\n" + "\n".join(tail)
        )


def adapt_acoustic_model(
    utterances: Sequence[tuple[str | Path, str]],
    out: str | Path,
    *,
    dictionary: str | Path | None = None,
    base: str | Path | None = None,
    method: str = "map",
    provenance: Mapping[str, Any] | None = None,
) -> Path:
    """Adapt ``base`` (default: the wheel's en-us model) to the speaker of ``utterances``.

    Args:
        utterances: (audio file, transcript) pairs; any rate and channel count (resampled
            to 16 kHz mono); transcripts are normalised like the recogniser's output.
        out: model directory to write (replaced if it exists).
        dictionary: pronunciations of every transcript word (default: the wheel's CMUdict).
        method: "map" (every Gaussian the speech touches) or "mllr" (one mean transform,
            written as ``mllr_matrix`` beside an unchanged copy of the base model).
        provenance: what the speech is (written into ``adaptation.json``).

    Returns the model directory, moved into place only when complete. Raises
    ``AdaptationError`` for unusable input (checked first), ``BackendUnavailableError``
    naming the Debian packages when the tools are missing.
    """
    if method not in METHODS:
        raise AdaptationError(f"unknown adaptation method {method!r}; valid: {METHODS}")
    base = Path(base) if base else wheel_acoustic_model()
    if not (base / "mdef").is_file() or not (base / "feat.params").is_file():
        raise CheckpointError(f"{str(base)!r} is not a pocketsphinx acoustic model directory")
    texts = [normalize(t) for _, t in utterances]
    if not utterances or not any(texts):
        raise AdaptationError("no transcribed speech to adapt on")
    dict_path = Path(dictionary) if dictionary else None
    lexicon = load_dictionary(dict_path)
    unknown = sorted({w for t in texts for w in t.split()} - set(lexicon))
    if unknown:
        raise AdaptationError(
            f"{len(unknown)} transcript words have no pronunciation in the dictionary: "
            f"{unknown[:10]} (pass a dictionary with them, e.g. lexicon.build_dictionary)"
        )
    if missing := missing_tools():
        pkgs = " ".join(sorted(set(missing.values())))
        raise BackendUnavailableError(
            f"acoustic adaptation needs {', '.join(missing)} (apt-get install {pkgs})"
        )
    out = Path(out)
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        log = tmp / "adapt.log"
        (tmp / "wav").mkdir()
        ids, seconds = [], 0.0
        with (tmp / "adapt.transcription").open("w") as trans:
            for i, ((path, _), text) in enumerate(zip(utterances, texts, strict=True)):
                if not text:
                    continue
                audio = load_audio(path)  # validated, 16 kHz mono float
                seconds += audio.size / SAMPLE_RATE
                pcm = float_to_int16(audio).astype("<i2")
                (tmp / "wav" / f"u{i:05d}.raw").write_bytes(pcm.tobytes())
                ids.append(f"u{i:05d}")
                trans.write(f"<s> {text} </s> (u{i:05d})\n")
        (tmp / "adapt.fileids").write_text("\n".join(ids) + "\n")
        hmm = tmp / "hmm"
        shutil.copytree(base, hmm, ignore=_NOT_MODEL)
        if not (hmm / "mixture_weights").is_file():
            write_s3_array(hmm / "mixture_weights", read_sendump(base / "sendump"))
        _run([_tool("pocketsphinx_mdef_convert") or "", "-text", str(base / "mdef"),
              str(hmm / "mdef.txt")], log)  # fmt: skip
        _run([_tool("sphinx_fe") or "", "-argfile", str(base / "feat.params"),
              "-samprate", str(SAMPLE_RATE), "-c", str(tmp / "adapt.fileids"),
              "-di", str(tmp / "wav"), "-do", str(tmp / "wav"), "-ei", "raw", "-eo", "mfc",
              "-raw", "yes", "-input_endian", "little"], log)  # fmt: skip
        params = dict(
            line.split(None, 1)
            for line in (base / "feat.params").read_text().split("\n")
            if line.startswith("-")
        )
        model = params.get("-model", "ptm").strip()
        ts2cb = {"ptm": ".ptm.", "semi": ".semi.", "cont": ".cont."}.get(model, ".cont.")
        accum = tmp / "accum"
        accum.mkdir()
        _run([_tool("bw") or "", "-hmmdir", str(hmm), "-moddeffn", str(hmm / "mdef.txt"),
              "-ts2cbfn", ts2cb, "-feat", params.get("-feat", "1s_c_d_dd").strip(),
              *(["-svspec", params["-svspec"].strip()] if "-svspec" in params else []),
              "-cmn", "current", "-agc", "none",
              "-dictfn", str(dict_path or cmudict_path()), "-fdictfn", str(hmm / "noisedict"),
              "-ctlfn", str(tmp / "adapt.fileids"), "-lsnfn", str(tmp / "adapt.transcription"),
              "-cepdir", str(tmp / "wav"), "-cepext", "mfc", "-accumdir", str(accum),
              "-timing", "no"], log)  # fmt: skip
        result = tmp / "result"
        shutil.copytree(base, result, ignore=_NOT_MODEL)
        if method == "map":
            (result / "sendump").unlink(missing_ok=True)  # the adapted weights replace it
            _run([_tool("map_adapt") or "", "-moddeffn", str(hmm / "mdef.txt"),
                  "-ts2cbfn", ts2cb, "-accumdir", str(accum),
                  *[a for f in _MODEL_FILES for a in (f"-{_flag(f)}fn", str(hmm / f))],
                  *[a for f in _MODEL_FILES for a in (f"-map{_flag(f)}fn", str(result / f))]],
                 log)  # fmt: skip
        else:
            _run([_tool("mllr_solve") or "", "-meanfn", str(hmm / "means"),
                  "-varfn", str(hmm / "variances"), "-outmllrfn", str(result / "mllr_matrix"),
                  "-accumdir", str(accum)], log)  # fmt: skip
        info = {
            "method": method,
            "base": str(base),
            "utterances": len(ids),
            "speech_s": round(seconds, 1),
            "date": dt.date.today().isoformat(),
            **(provenance or {}),
        }
        (result / "adaptation.json").write_text(json.dumps(info, indent=1) + "\n")
        shutil.copy(log, result / "adapt.log")
        _install(result, out)
    return out


def _install(result: Path, out: Path) -> None:
    """Move a finished model into place atomically: copied beside ``out``, then renamed, so a
    reader never sees a half-written model (one with ``adaptation.json`` but not ``means``)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        shutil.copytree(result, staging, dirs_exist_ok=True)
        if out.exists():  # replacing an older model: move it aside first
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            os.replace(out, old / "model")
            shutil.rmtree(old, ignore_errors=True)
        try:
            os.replace(staging, out)
        except OSError:  # another builder installed it meanwhile: keep theirs if complete
            if not (out / "adaptation.json").is_file():
                raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _flag(model_file: str) -> str:
    return {"means": "mean", "variances": "var", "mixture_weights": "mixw",
            "transition_matrices": "tmat"}[model_file]  # fmt: skip

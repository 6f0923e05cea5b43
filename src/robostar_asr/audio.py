"""Audio conversion: files, int16 <-> float, channel mixdown, polyphase resampling to 16 kHz.

Every recogniser in this package takes *float32 mono at 16 kHz in [-1, 1]* (shape (N,)).
This module turns anything else into that:

- ``load_audio(path)``: WAV/FLAC/OGG (anything libsndfile reads) -> (N,) float32 at 16 kHz;
- ``to_mono``: channel mixdown by averaging, (N, C) -> (N,);
- ``resample``: polyphase FIR resampling (``scipy.signal.resample_poly``, Kaiser window),
  exact rational ratio ``rate_out / rate_in`` reduced by their gcd;
- ``StreamResampler``: the same filter applied chunk by chunk over an unbounded stream with
  bounded memory; its output equals ``resample`` of the concatenated input (same length,
  same samples) whatever the chunking;
- ``int16_to_float`` / ``float_to_int16``: full scale 32768 / 32767, out-of-range floats
  clipped (never wrapped).

Clipping policy: float input outside [-1, 1] (float WAVs, resampling overshoot of clipped
speech) is clipped to [-1, 1]; ``clipped_fraction`` reports how much of a signal sits at
full scale so callers can log it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from scipy.signal import resample_poly

from robostar_asr.exceptions import AudioDecodeError, AudioFormatError

__all__ = [
    "SAMPLE_RATE",
    "StreamResampler",
    "as_float_mono",
    "clipped_fraction",
    "float_to_int16",
    "int16_to_float",
    "iter_file_blocks",
    "load_audio",
    "resample",
    "to_mono",
]

SAMPLE_RATE = 16000  # the rate every recogniser takes [Hz]
_INT16_SCALE = 32768.0


def _check_rate(rate: int, what: str) -> int:
    if isinstance(rate, bool) or not isinstance(rate, (int, np.integer)) or rate <= 0:
        raise AudioFormatError(f"{what} must be a positive integer [Hz], got {rate!r}")
    return int(rate)


def int16_to_float(samples: np.ndarray) -> np.ndarray:
    """int16 PCM -> float32 in [-1, 1) (divides by 32768). Any shape is kept."""
    samples = np.asarray(samples)
    if samples.dtype != np.int16:
        raise AudioFormatError(f"int16_to_float expects int16 samples, got dtype {samples.dtype}")
    return samples.astype(np.float32) / np.float32(_INT16_SCALE)


def float_to_int16(samples: np.ndarray) -> np.ndarray:
    """float in [-1, 1] -> int16 PCM; values beyond full scale are clipped, NaN rejected."""
    x = np.asarray(samples, dtype=np.float64)
    if not np.all(np.isfinite(x)):
        raise AudioFormatError("float_to_int16 got non-finite samples (NaN or inf)")
    return np.clip(np.round(x * _INT16_SCALE), -32768, 32767).astype(np.int16)


def clipped_fraction(samples: np.ndarray, *, level: float = 0.999) -> float:
    """Fraction of samples whose magnitude is at or above ``level`` of full scale."""
    x = np.asarray(samples)
    if x.size == 0:
        return 0.0
    if x.dtype == np.int16:
        x = int16_to_float(x)
    return float(np.mean(np.abs(x) >= level))


def to_mono(samples: np.ndarray) -> np.ndarray:
    """Mix down (N,) or (N, C) audio to (N,) float32 by averaging the channels."""
    x = np.asarray(samples)
    if x.dtype == np.int16:
        x = int16_to_float(x)
    if x.ndim == 1:
        return x.astype(np.float32, copy=False)
    if x.ndim != 2 or x.shape[1] == 0:
        raise AudioFormatError(f"audio must have shape (N,) or (N, C) with C >= 1, got {x.shape}")
    return x.mean(axis=1, dtype=np.float64).astype(np.float32)


def _ratio(rate_in: int, rate_out: int) -> tuple[int, int]:
    g = math.gcd(rate_in, rate_out)
    return rate_out // g, rate_in // g


def resample(samples: np.ndarray, rate_in: int, rate_out: int = SAMPLE_RATE) -> np.ndarray:
    """Polyphase resampling of mono (N,) float audio from ``rate_in`` to ``rate_out`` [Hz].

    Output length is ``ceil(N * rate_out / rate_in)``; output is float32 clipped to [-1, 1].
    """
    rate_in = _check_rate(rate_in, "rate_in")
    rate_out = _check_rate(rate_out, "rate_out")
    x = np.asarray(samples, dtype=np.float32)
    if x.ndim != 1:
        raise AudioFormatError(f"resample expects mono (N,) audio, got shape {x.shape}")
    if rate_in == rate_out or x.size == 0:
        return np.clip(x, -1.0, 1.0)
    up, down = _ratio(rate_in, rate_out)
    y = resample_poly(x, up, down).astype(np.float32)
    return np.clip(y, -1.0, 1.0)


class StreamResampler:
    """Chunk-wise polyphase resampling with a fixed look-ahead and bounded memory.

    Internally the input is processed in blocks whose length is a multiple of ``down``;
    each block is filtered together with ``pad`` input samples of context on either side
    (``pad`` >= the filter's half length in input samples, a multiple of ``down``), and only
    the output samples belonging to the block are kept. Both this and the offline
    ``resample`` treat samples outside the stream as zeros, so the concatenated output of
    ``push``/``flush`` equals ``resample`` of the whole stream. ``push`` lags the input by
    up to ``pad + down`` input samples until ``flush``. Memory: O(chunk + pad) samples.
    """

    def __init__(self, rate_in: int, rate_out: int = SAMPLE_RATE) -> None:
        self.rate_in = _check_rate(rate_in, "rate_in")
        self.rate_out = _check_rate(rate_out, "rate_out")
        self.up, self.down = _ratio(self.rate_in, self.rate_out)
        half_len_in = math.ceil(10 * max(self.up, self.down) / self.up) + 1  # scipy's default
        self.pad = self.down * math.ceil(half_len_in / self.down)
        self.reset()

    def reset(self) -> None:
        """Forget all input: the next ``push`` starts a new stream."""
        # _buf holds [context (pad, zeros at start) | pending input not yet emitted]
        self._buf = np.zeros(self.pad, dtype=np.float32)
        self._n_in = 0  # input samples received
        self._n_out = 0  # output samples emitted

    @property
    def identity(self) -> bool:
        return self.up == self.down

    def push(self, samples: np.ndarray) -> np.ndarray:
        """Add mono float input; return the output samples that are final so far."""
        x = np.asarray(samples, dtype=np.float32)
        if x.ndim != 1:
            raise AudioFormatError(f"StreamResampler expects mono (N,) audio, got {x.shape}")
        self._n_in += x.size
        if self.identity:
            self._n_out += x.size
            return np.clip(x, -1.0, 1.0)
        self._buf = np.concatenate([self._buf, x])
        pending = self._buf.size - self.pad  # samples after the left context
        ready = ((pending - self.pad) // self.down) * self.down  # need right context too
        if ready <= 0:
            return np.zeros(0, dtype=np.float32)
        return self._emit(ready, right_context=self.pad)

    def flush(self) -> np.ndarray:
        """Emit the rest (right edge filtered against zeros) and reset to a fresh stream."""
        if self.identity:
            self.reset()
            return np.zeros(0, dtype=np.float32)
        pending = self._buf.size - self.pad
        total_out = math.ceil(self._n_in * self.up / self.down)
        if pending > 0:
            self._buf = np.concatenate([self._buf, np.zeros(self.pad, np.float32)])
            y = self._emit(pending, right_context=self.pad, exact_count=total_out - self._n_out)
        else:
            y = np.zeros(0, dtype=np.float32)
        self.reset()
        return y

    def _emit(self, n: int, *, right_context: int, exact_count: int | None = None) -> np.ndarray:
        seg = self._buf[: self.pad + n + right_context]
        y = resample_poly(seg, self.up, self.down)
        lo = self.pad * self.up // self.down
        count = n * self.up // self.down if exact_count is None else exact_count
        out = np.clip(y[lo : lo + count], -1.0, 1.0).astype(np.float32)
        self._buf = self._buf[n:]  # keep the last pad samples of context + pending
        self._n_out += out.size
        return out


def as_float_mono(samples: np.ndarray, rate: int) -> np.ndarray:
    """Any (N,) or (N, C) int16/float audio at ``rate`` -> (N',) float32 mono at 16 kHz."""
    rate = _check_rate(rate, "sample rate")
    x = np.asarray(samples)
    if x.dtype != np.int16 and not np.issubdtype(x.dtype, np.floating):
        raise AudioFormatError(f"audio dtype must be int16 or float, got {x.dtype}")
    x = to_mono(x)
    if not np.all(np.isfinite(x)):
        raise AudioFormatError("audio contains non-finite samples (NaN or inf)")
    return resample(x, rate, SAMPLE_RATE)


def _open_error(path: Path, exc: Exception) -> AudioDecodeError:
    return AudioDecodeError(f"cannot decode audio file {str(path)!r}: {exc}")


def load_audio(path: str | Path) -> np.ndarray:
    """Read an audio file (WAV, FLAC, ...) -> (N,) float32 mono at 16 kHz in [-1, 1].

    A truncated file (data shorter than its header says) yields the samples that are there;
    a missing, empty or corrupted file raises ``AudioDecodeError``.
    """
    import soundfile as sf

    path = Path(path)
    if not path.is_file():
        raise AudioDecodeError(f"audio file {str(path)!r} does not exist")
    try:
        data, rate = sf.read(str(path), dtype="float32", always_2d=True)
    except (sf.LibsndfileError, RuntimeError, TypeError, ValueError) as exc:
        raise _open_error(path, exc) from None
    return as_float_mono(data, rate)


def iter_file_blocks(path: str | Path, *, block_s: float = 0.1) -> Iterator[np.ndarray]:
    """Stream a file as float32 mono 16 kHz blocks of about ``block_s`` [s] (bounded memory)."""
    import soundfile as sf

    if not block_s > 0:
        raise AudioFormatError(f"block_s must be > 0 [s], got {block_s!r}")
    path = Path(path)
    if not path.is_file():
        raise AudioDecodeError(f"audio file {str(path)!r} does not exist")
    try:
        f = sf.SoundFile(str(path))
    except (sf.LibsndfileError, RuntimeError, TypeError, ValueError) as exc:
        raise _open_error(path, exc) from None
    with f:
        rs = StreamResampler(f.samplerate, SAMPLE_RATE)
        frames = max(1, round(block_s * f.samplerate))
        while True:
            try:
                block = f.read(frames, dtype="float32", always_2d=True)
            except (sf.LibsndfileError, RuntimeError) as exc:
                raise _open_error(path, exc) from None
            if block.shape[0] == 0:
                break
            mono = to_mono(block)
            if not np.all(np.isfinite(mono)):
                raise AudioDecodeError(f"audio file {str(path)!r} holds non-finite samples")
            out = rs.push(mono)
            if out.size:
                yield out
        tail = rs.flush()
        if tail.size:
            yield tail

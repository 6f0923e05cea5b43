"""Audio sources: AudioChunk decoding (validation, rates, channels), files, microphone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from robostar_asr.audio import float_to_int16, load_audio, resample
from robostar_asr.exceptions import BackendUnavailableError, BadChunkError, SourceError
from robostar_asr.sources import ChunkDecoder, FileSource, MicrophoneSource


def _pcm(seconds: float, rate: int, channels: int) -> np.ndarray:
    t = np.arange(round(seconds * rate)) / rate
    x = 0.3 * np.sin(2 * np.pi * 300 * t)
    return float_to_int16(np.repeat(x[:, None], channels, axis=1)).reshape(-1)


@pytest.mark.parametrize(("rate", "channels", "samples", "match"), [
    (0, 1, [1, 2], "sample_rate"),
    (16000, 0, [1, 2], "channels"),
    (16000, 2, [1, 2, 3], "multiple of channels"),
    (10**6, 1, [1], "sample_rate"),
    (16000, 1, np.zeros(4, np.float32) + 0.5, "int16"),
])  # fmt: skip
def test_bad_chunks_raise_named_errors(rate, channels, samples, match) -> None:
    with pytest.raises(BadChunkError, match=match):
        ChunkDecoder().decode(rate, channels, samples)


def test_stereo_48k_chunks_equal_offline_conversion() -> None:
    pcm = _pcm(1.0, 48000, 2)
    dec = ChunkDecoder()
    out = [dec.decode(48000, 2, pcm[i : i + 1234]) for i in range(0, pcm.size, 1234)]
    streamed = np.concatenate([*out, dec.flush()])
    offline = resample(pcm.reshape(-1, 2).astype(np.float32).mean(axis=1) / 32768, 48000)
    assert streamed.size == offline.size
    assert np.allclose(streamed, offline, atol=1e-5)


def test_format_change_mid_stream_restarts_the_resampler() -> None:
    dec = ChunkDecoder()
    a = dec.decode(16000, 1, _pcm(0.5, 16000, 1))
    b = dec.decode(8000, 1, _pcm(0.5, 8000, 1))
    c = dec.decode(44100, 2, _pcm(0.5, 44100, 2))
    total = a.size + b.size + c.size + dec.flush().size
    assert abs(total - 3 * 8000) <= 2


def test_empty_chunk_gives_empty_audio() -> None:
    assert ChunkDecoder().decode(16000, 1, np.zeros(0, np.int16)).size == 0


def test_file_source_equals_load_audio(tmp_path: Path) -> None:
    path = tmp_path / "a.flac"
    sf.write(str(path), _pcm(0.7, 22050, 2).reshape(-1, 2), 22050)
    chunks = list(FileSource(path, chunk_s=0.05))
    assert all(c.dtype == np.float32 and c.ndim == 1 for c in chunks)
    assert np.allclose(np.concatenate(chunks), load_audio(path), atol=1e-6)
    with pytest.raises(SourceError, match="chunk_s"):
        FileSource(path, chunk_s=0)


def test_file_source_can_pace_in_real_time(tmp_path: Path) -> None:
    import time

    path = tmp_path / "a.wav"
    sf.write(str(path), _pcm(0.3, 16000, 1), 16000)
    t0 = time.perf_counter()
    list(FileSource(path, chunk_s=0.1, realtime=True))
    assert time.perf_counter() - t0 >= 0.25


def test_microphone_needs_sounddevice() -> None:
    try:
        import sounddevice  # noqa: F401
    except (ImportError, OSError):
        with pytest.raises(BackendUnavailableError, match="sounddevice"):
            MicrophoneSource()
    else:
        pytest.skip("sounddevice is installed; no microphone is assumed in tests")

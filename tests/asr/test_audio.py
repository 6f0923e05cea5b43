"""Audio conversion: int16/float, mixdown, polyphase resampling (offline == streaming), files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from robostar_asr.audio import (
    StreamResampler,
    as_float_mono,
    clipped_fraction,
    float_to_int16,
    int16_to_float,
    iter_file_blocks,
    load_audio,
    resample,
    to_mono,
)
from robostar_asr.exceptions import AudioDecodeError, AudioFormatError


def _sine(freq: float, rate: int, seconds: float = 1.0, amp: float = 0.5) -> np.ndarray:
    t = np.arange(round(rate * seconds)) / rate
    return (amp * np.sin(2 * np.pi * freq * t)).astype(np.float32)


def _peak_hz(x: np.ndarray, rate: int) -> float:
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    return float(np.fft.rfftfreq(x.size, 1 / rate)[np.argmax(spec)])


def test_int16_float_round_trip_and_clipping() -> None:
    pcm = np.array([-32768, -1, 0, 1, 32767], dtype=np.int16)
    assert np.array_equal(float_to_int16(int16_to_float(pcm)), pcm)
    assert int16_to_float(pcm)[0] == -1.0
    clipped = float_to_int16(np.array([1.5, -2.0, 0.5], dtype=np.float32))
    assert clipped.tolist() == [32767, -32768, 16384]  # clipped, never wrapped
    with pytest.raises(AudioFormatError, match="non-finite"):
        float_to_int16(np.array([0.0, np.nan]))
    with pytest.raises(AudioFormatError, match="int16"):
        int16_to_float(np.zeros(3, dtype=np.int32))


def test_clipped_fraction_counts_full_scale_samples() -> None:
    x = np.clip(_sine(440, 16000, amp=4.0), -1, 1)
    assert 0.5 < clipped_fraction(x) < 1.0
    assert clipped_fraction(_sine(440, 16000, amp=0.5)) == 0.0
    assert clipped_fraction(np.zeros(0)) == 0.0


def test_to_mono_averages_channels() -> None:
    x = np.stack([np.ones(4), -np.ones(4), np.full(4, 0.5)], axis=1)
    assert np.allclose(to_mono(x), 0.5 / 3)
    assert to_mono(np.ones(3)).dtype == np.float32
    with pytest.raises(AudioFormatError, match="shape"):
        to_mono(np.zeros((2, 0)))


@pytest.mark.parametrize("rate", [8000, 11025, 22050, 44100, 48000])
def test_resample_keeps_frequency_and_length(rate: int) -> None:
    x = _sine(1000.0, rate)
    y = resample(x, rate)
    assert y.dtype == np.float32
    assert y.size == int(np.ceil(x.size * 16000 / rate))
    assert abs(_peak_hz(y, 16000) - 1000.0) <= 2.0
    # amplitude preserved in the pass band (edges excluded)
    assert np.isclose(np.abs(y[800:-800]).max(), 0.5, atol=0.02)


def test_resample_removes_content_above_the_new_nyquist() -> None:
    x = _sine(12000.0, 48000)  # above 8 kHz: must not alias into the 16 kHz signal
    y = resample(x, 48000)
    assert np.sqrt(np.mean(y[800:-800] ** 2)) < 0.01


@pytest.mark.parametrize("rate", [8000, 22050, 44100, 48000, 16000])
def test_stream_resampler_equals_offline_for_any_chunking(rate: int) -> None:
    rng = np.random.default_rng(rate)
    x = (rng.standard_normal(30000) * 0.1).astype(np.float32)
    offline = resample(x, rate)
    rs = StreamResampler(rate)
    out, i = [], 0
    while i < x.size:
        n = int(rng.integers(1, 2500))
        out.append(rs.push(x[i : i + n]))
        i += n
    out.append(rs.flush())
    streamed = np.concatenate(out)
    assert streamed.size == offline.size
    assert np.allclose(streamed, offline, atol=1e-6)


def test_stream_resampler_memory_is_bounded() -> None:
    rs = StreamResampler(44100)
    chunk = np.zeros(4410, dtype=np.float32)
    for _ in range(200):
        rs.push(chunk)
    assert rs._buf.size <= chunk.size + 2 * rs.pad + rs.down


def test_as_float_mono_rejects_bad_input() -> None:
    with pytest.raises(AudioFormatError, match="positive"):
        as_float_mono(np.zeros(10, np.float32), 0)
    with pytest.raises(AudioFormatError, match="non-finite"):
        as_float_mono(np.array([0.0, np.inf], np.float32), 16000)
    with pytest.raises(AudioFormatError, match="dtype"):
        as_float_mono(np.zeros(10, np.int32), 16000)


@pytest.mark.parametrize(("fmt", "subtype"), [("WAV", "PCM_16"), ("FLAC", "PCM_24"),
                                              ("WAV", "FLOAT")])  # fmt: skip
def test_load_audio_stereo_44k_files(tmp_path: Path, fmt: str, subtype: str) -> None:
    x = _sine(500.0, 44100, seconds=0.5)
    stereo = np.stack([x, x], axis=1)
    path = tmp_path / f"a.{fmt.lower()}"
    sf.write(str(path), stereo, 44100, format=fmt, subtype=subtype)
    y = load_audio(path)
    assert y.ndim == 1 and y.dtype == np.float32
    assert y.size == int(np.ceil(x.size * 16000 / 44100))
    assert abs(_peak_hz(y, 16000) - 500.0) <= 4.0
    blocks = np.concatenate(list(iter_file_blocks(path, block_s=0.037)))
    assert np.allclose(blocks, y, atol=1e-6)  # streaming read == whole-file read


def test_float_wav_beyond_full_scale_is_clipped(tmp_path: Path) -> None:
    path = tmp_path / "loud.wav"
    sf.write(str(path), _sine(300.0, 16000, amp=3.0), 16000, subtype="FLOAT")
    y = load_audio(path)
    assert y.max() <= 1.0 and y.min() >= -1.0
    assert clipped_fraction(y) > 0.3


def test_truncated_file_yields_the_samples_present(tmp_path: Path) -> None:
    path = tmp_path / "t.wav"
    sf.write(str(path), _sine(300.0, 16000), 16000, subtype="PCM_16")
    data = path.read_bytes()
    path.write_bytes(data[: 44 + 2 * 4000])  # header says 16000 frames, 4000 are left
    y = load_audio(path)
    assert 3000 <= y.size <= 4000
    assert np.all(np.isfinite(y))


def test_corrupted_missing_and_empty_files_raise(tmp_path: Path) -> None:
    junk = tmp_path / "junk.wav"
    junk.write_bytes(np.random.default_rng(0).bytes(5000))
    with pytest.raises(AudioDecodeError, match=r"junk\.wav"):
        load_audio(junk)
    empty = tmp_path / "empty.flac"
    empty.write_bytes(b"")
    with pytest.raises(AudioDecodeError):
        load_audio(empty)
    with pytest.raises(AudioDecodeError, match="does not exist"):
        load_audio(tmp_path / "nope.wav")
    with pytest.raises(AudioDecodeError):
        list(iter_file_blocks(junk))

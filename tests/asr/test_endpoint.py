"""Voice-activity endpointing on synthetic speech-plus-silence streams and on espeak-ng speech."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_asr.endpoint import (
    Endpointer,
    EndpointerConfig,
    SpeechAudio,
    SpeechEnded,
    SpeechStarted,
    frame_features,
    segment,
)
from robostar_asr.exceptions import AudioFormatError, EndpointerConfigError
from tests.asr.conftest import low_noise

SR = 16000


def voiced(seconds: float, *, f0: float = 140.0, amp: float = 0.1, seed: int = 0) -> np.ndarray:
    """Speech-like signal: harmonics of f0 up to 3.5 kHz, 4 Hz syllabic modulation."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * SR)) / SR
    x = sum(np.sin(2 * np.pi * k * f0 * t + rng.uniform(0, 6.28)) / k
            for k in range(1, int(3500 // f0)))  # fmt: skip
    env = 0.6 + 0.4 * np.sin(2 * np.pi * 4.0 * t)
    x = x * env
    return (amp * x / np.abs(x).max()).astype(np.float32)


def chunks(x: np.ndarray, n: int) -> list[np.ndarray]:
    return [x[i : i + n] for i in range(0, x.size, n)]


def spans(x: np.ndarray, cfg: EndpointerConfig | None = None, n: int = 1600):
    return [(u.start_s, u.speech_end_s, u.end_s, u.forced) for u in segment(chunks(x, n), cfg)]


def test_features_separate_voiced_speech_from_white_noise() -> None:
    frames = np.stack([voiced(0.02), np.random.default_rng(0).standard_normal(320) * 0.1])
    energy, ratio = frame_features(frames)
    assert ratio[0] > 0.9 and 0.35 < ratio[1] < 0.6
    assert np.isclose(energy[1], 10 * np.log10(np.mean(frames[1] ** 2)), atol=1e-6)


def test_three_utterances_with_boundaries() -> None:
    x = np.concatenate(
        [
            low_noise(1.0),
            voiced(1.0),
            low_noise(1.0, seed=1),
            voiced(1.5, seed=2),
            low_noise(0.8, seed=3),
            voiced(0.7, seed=4),
            low_noise(1.0, seed=5),
        ]
    )
    got = spans(x)
    onsets, ends = [1.0, 3.0, 5.3], [2.0, 4.5, 6.0]
    assert len(got) == 3
    for (start, speech_end, end, forced), on, off in zip(got, onsets, ends, strict=True):
        assert on - 0.2 - 0.05 <= start <= on  # pre-roll before the onset
        assert abs(speech_end - off) <= 0.05
        assert abs(end - (off + EndpointerConfig.hangover_s)) <= 0.05  # hangover
        assert not forced


@pytest.mark.parametrize("n", [1, 160, 333, 1600, 16000])
def test_result_does_not_depend_on_chunking(n: int) -> None:
    x = np.concatenate([low_noise(0.5), voiced(0.8), low_noise(0.9), voiced(0.6), low_noise(0.5)])
    assert spans(x, n=n) == spans(x, n=x.size)


def test_gap_shorter_than_hangover_does_not_split() -> None:
    x = np.concatenate([low_noise(0.5), voiced(0.6), low_noise(0.2), voiced(0.6), low_noise(1.0)])
    assert len(spans(x)) == 1
    y = np.concatenate([low_noise(0.5), voiced(0.6), low_noise(0.6), voiced(0.6), low_noise(1.0)])
    assert len(spans(y)) == 2


def test_silence_and_noise_only_give_no_utterance() -> None:
    assert spans(np.zeros(5 * SR, np.float32)) == []
    assert spans(low_noise(5.0)) == []
    loud_white = (np.random.default_rng(1).standard_normal(5 * SR) * 0.2).astype(np.float32)
    assert spans(loud_white) == []
    hum = (0.3 * np.sin(2 * np.pi * 50 * np.arange(5 * SR) / SR)).astype(np.float32)
    assert spans(hum) == []


def test_clipped_speech_is_still_one_utterance() -> None:
    x = np.clip(voiced(1.0, amp=1.0) * 20, -1.0, 1.0)
    got = spans(np.concatenate([low_noise(1.0), x, low_noise(1.0)]))
    assert len(got) == 1


def test_short_click_is_discarded_and_long_speech_is_cut() -> None:
    click = np.concatenate([low_noise(1.0), voiced(0.1), low_noise(1.0)])
    ep = Endpointer()
    events = ep.process(click) + ep.flush()
    assert any(type(e).__name__ == "SpeechDiscarded" for e in events)
    assert not any(isinstance(e, SpeechEnded) for e in events)
    cfg = EndpointerConfig(max_utterance_s=2.0)
    got = spans(np.concatenate([low_noise(0.5), voiced(5.0), low_noise(1.0)]), cfg)
    assert len(got) == 3
    assert [g[3] for g in got] == [True, True, False]
    assert all(g[2] - g[0] <= 2.0 + 1e-9 for g in got)


def test_flush_ends_an_utterance_running_at_end_of_stream() -> None:
    got = spans(np.concatenate([low_noise(0.5), voiced(1.0)]))
    assert len(got) == 1 and abs(got[0][2] - 1.5) < 1e-3


def test_events_stream_the_utterance_audio_exactly() -> None:
    x = np.concatenate([low_noise(1.0), voiced(1.0), low_noise(1.0)])
    ep = Endpointer()
    streamed, utt = [], None
    for c in chunks(x, 1000):
        for ev in ep.process(c):
            if isinstance(ev, (SpeechStarted, SpeechAudio)):
                streamed.append(ev.audio)
            elif isinstance(ev, SpeechEnded):
                utt = ev.utterance
    assert utt is not None and utt.audio is not None
    assert np.array_equal(np.concatenate(streamed), utt.audio)
    assert np.array_equal(utt.audio, x[utt.start_sample : utt.end_sample])


def test_long_stream_has_bounded_memory() -> None:
    """Five minutes of talk (10 s utterances, 3 s pauses) and steady noise, in 0.1 s chunks."""
    cfg = EndpointerConfig(max_utterance_s=4.0, keep_audio=False)
    ep = Endpointer(cfg)
    talk = np.concatenate([voiced(10.0), low_noise(3.0)])
    peak, n_end = 0, 0
    for _ in range(23):  # 23 * 13 s = 299 s
        for c in chunks(talk, 1600):
            n_end += sum(isinstance(e, SpeechEnded) for e in ep.process(c))
            peak = max(peak, ep.buffered_samples())
    bound = (cfg.max_utterance_s + cfg.pre_roll_s + cfg.onset_s + 2 * cfg.frame_s) * SR
    assert peak <= bound
    assert n_end == 23 * 3  # each 10 s utterance cut into 4 + 4 + 2 s


def test_bad_input_and_config() -> None:
    ep = Endpointer()
    with pytest.raises(AudioFormatError, match="non-finite"):
        ep.process(np.array([0.0, np.nan], np.float32))
    with pytest.raises(AudioFormatError, match="shape"):
        ep.process(np.zeros((10, 2), np.float32))
    assert ep.process(np.zeros(0, np.float32)) == []
    with pytest.raises(EndpointerConfigError, match="hangover_s"):
        Endpointer(EndpointerConfig(hangover_s=0.0))
    with pytest.raises(EndpointerConfigError, match="min_band_ratio"):
        Endpointer(EndpointerConfig(min_band_ratio=1.5))
    with pytest.raises(EndpointerConfigError, match="max_utterance_s"):
        Endpointer(EndpointerConfig(min_speech_s=5.0, max_utterance_s=2.0))


def test_espeak_sentences_are_separated(test_clips) -> None:
    parts = [low_noise(1.0)]
    for _, audio in test_clips[:3]:
        parts += [audio, low_noise(1.0, seed=len(parts))]
    assert len(spans(np.concatenate(parts))) == 3

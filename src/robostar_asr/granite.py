"""Granite Speech (the paper's frozen ASR, Granite Speech 4.1) through ``transformers``.

``GraniteSpeechRecognizer.from_pretrained(DIR)`` loads a local checkpoint directory
(``config.json``, weights, tokenizer files; the real checkpoint also ships a LoRA adapter,
which needs ``peft``). Nothing is downloaded. torch and transformers are imported only
here, only when a Granite recogniser is built.

Audio features: the checkpoint's own ``GraniteSpeechFeatureExtractor`` needs torchaudio;
when torchaudio is not installed the same features are computed by ``log_mel_features``
(torch STFT, periodic Hann window of ``win_length`` centred in ``n_fft``, reflect padding,
power spectrum, HTK mel filters without normalisation, log10 clipped 8 decades below the
maximum, scaled ``/4 + 1``, pairs of frames stacked: shape (1, T // 2, 2 * n_mels)).

Decoding: the prompt (the checkpoint's chat template if it has one) holds the audio
placeholder token repeated once per projector output frame; greedy decoding.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from robostar_asr.audio import SAMPLE_RATE
from robostar_asr.exceptions import BackendUnavailableError, CheckpointError, RecognizerError
from robostar_asr.recognizer import Timing, Transcript, check_audio
from robostar_asr.text import normalize

__all__ = ["DEFAULT_PROMPT", "GraniteSpeechRecognizer", "log_mel_features", "num_audio_tokens"]

DEFAULT_PROMPT = "can you transcribe the speech into a written format?"
AUDIO_TOKEN = "<|audio|>"
_MEL_DEFAULTS = {"n_fft": 512, "win_length": 400, "hop_length": 160, "n_mels": 80}


def _import_torch() -> Any:
    try:
        import torch
    except ImportError as exc:
        raise BackendUnavailableError(f"Granite Speech needs torch: {exc}") from None
    return torch


def log_mel_features(
    audio: np.ndarray, *, n_fft: int = 512, win_length: int = 400, hop_length: int = 160,
    n_mels: int = 80,
) -> Any:  # fmt: skip
    """Granite Speech encoder input for (N,) float32 16 kHz audio -> tensor (1, T//2, 2*n_mels).

    T = N // hop_length + 1 mel frames (the last one dropped if T is odd).
    """
    torch = _import_torch()
    from transformers.audio_utils import mel_filter_bank

    x = torch.from_numpy(np.ascontiguousarray(audio, dtype=np.float32))
    window = torch.hann_window(win_length, periodic=True)
    spec = torch.stft(
        x, n_fft=n_fft, hop_length=hop_length, win_length=win_length, window=window,
        center=True, pad_mode="reflect", return_complex=True,
    ).abs() ** 2  # (n_fft//2+1, T)  # fmt: skip
    fb = mel_filter_bank(
        num_frequency_bins=n_fft // 2 + 1, num_mel_filters=n_mels, min_frequency=0.0,
        max_frequency=SAMPLE_RATE / 2, sampling_rate=SAMPLE_RATE, norm=None, mel_scale="htk",
    )  # (n_freq, n_mels)  # fmt: skip
    mel = torch.from_numpy(fb.T.astype(np.float32)) @ spec  # (n_mels, T)
    logmel = mel.T.clamp(min=1e-10).log10()  # (T, n_mels)
    logmel = torch.maximum(logmel, logmel.max() - 8.0) / 4 + 1
    if logmel.shape[0] % 2 == 1:
        logmel = logmel[:-1]
    return logmel.reshape(1, -1, 2 * n_mels)  # (1, T//2, 2*n_mels)


def num_audio_tokens(
    n_samples: int, *, hop_length: int, window_size: int, downsample_rate: int
) -> int:
    """Projector output frames (= audio placeholder tokens) for ``n_samples`` of audio."""
    encoder_length = (n_samples // hop_length + 1) // 2
    return math.ceil(encoder_length / window_size) * (window_size // downsample_rate)


class GraniteSpeechRecognizer:
    """Granite Speech ``GraniteSpeechForConditionalGeneration`` as a ``Recognizer``.

    Build with ``from_pretrained``; the constructor takes already-loaded objects.
    """

    def __init__(
        self,
        model: Any,
        tokenizer: Any,
        *,
        feature_extractor: Any = None,
        mel: dict[str, int] | None = None,
        prompt: str = DEFAULT_PROMPT,
        max_new_tokens: int = 200,
        device: str = "cpu",
    ) -> None:
        self.model = model.eval()
        self.tokenizer = tokenizer
        self.feature_extractor = feature_extractor
        self.mel = dict(_MEL_DEFAULTS, **(mel or {}))
        self.prompt = prompt
        self.max_new_tokens = max_new_tokens
        self.device = device
        token_id = tokenizer.convert_tokens_to_ids(AUDIO_TOKEN)
        if token_id is None or token_id == tokenizer.unk_token_id:
            raise CheckpointError(f"the tokenizer has no audio token {AUDIO_TOKEN!r}")
        if token_id != model.config.audio_token_index:
            raise CheckpointError(
                f"tokenizer id of {AUDIO_TOKEN!r} ({token_id}) != config.audio_token_index "
                f"({model.config.audio_token_index})"
            )

    @classmethod
    def from_pretrained(
        cls, path: str | Path, *, device: str = "cpu", dtype: str | None = None, **kwargs: Any
    ) -> GraniteSpeechRecognizer:
        """Load model, tokenizer (and, with torchaudio, the feature extractor) from ``path``."""
        path = Path(path) if path else Path()
        if not str(path) or not (path / "config.json").is_file():
            raise CheckpointError(
                f"Granite Speech checkpoint directory {str(path)!r} has no config.json "
                "(weights cannot be downloaded here: point to a local copy)"
            )
        torch = _import_torch()
        try:
            from transformers import AutoTokenizer, GraniteSpeechForConditionalGeneration
        except ImportError as exc:
            raise BackendUnavailableError(f"Granite Speech needs transformers: {exc}") from None
        torch_dtype = getattr(torch, dtype) if dtype else None
        try:
            model = GraniteSpeechForConditionalGeneration.from_pretrained(
                str(path), dtype=torch_dtype, local_files_only=True
            ).to(device)
            tokenizer = AutoTokenizer.from_pretrained(str(path), local_files_only=True)
        except (OSError, ValueError) as exc:
            raise CheckpointError(f"cannot load Granite Speech from {str(path)!r}: {exc}") from None
        fe = None
        mel: dict[str, int] = {}
        pre = path / "preprocessor_config.json"
        if pre.is_file():
            cfg = json.loads(pre.read_text(encoding="utf-8"))
            mel = {k: int(cfg[k]) for k in _MEL_DEFAULTS if k in cfg}
            try:
                import torchaudio  # noqa: F401
                from transformers import GraniteSpeechFeatureExtractor

                fe = GraniteSpeechFeatureExtractor.from_pretrained(str(path))
            except ImportError:
                fe = None  # our torch implementation of the same features
        return cls(model, tokenizer, feature_extractor=fe, mel=mel, device=device, **kwargs)

    def _prompt_ids(self, n_audio: int) -> tuple[Any, Any]:
        content = AUDIO_TOKEN + self.prompt
        if getattr(self.tokenizer, "chat_template", None):
            text = self.tokenizer.apply_chat_template(
                [{"role": "user", "content": content}], tokenize=False, add_generation_prompt=True
            )
        else:
            text = f"USER: {content}\n ASSISTANT:"
        text = text.replace(AUDIO_TOKEN, AUDIO_TOKEN * n_audio)
        enc = self.tokenizer(text, return_tensors="pt")
        return enc["input_ids"].to(self.device), enc["attention_mask"].to(self.device)

    def features(self, audio: np.ndarray) -> tuple[Any, int]:
        """Encoder input tensor and number of audio tokens for (N,) float32 audio."""
        cfg = self.model.config
        if self.feature_extractor is not None:
            out = self.feature_extractor(audio, device=self.device)
            return out["input_features"], int(out["audio_embed_sizes"][0])
        feats = log_mel_features(audio, **self.mel)
        n = num_audio_tokens(
            audio.size,
            hop_length=self.mel["hop_length"],
            window_size=cfg.window_size,
            downsample_rate=cfg.downsample_rate,
        )
        return feats, n

    def transcribe(self, audio: np.ndarray) -> Transcript:
        """Greedy transcription of (N,) float32 mono 16 kHz audio (empty audio -> "")."""
        torch = _import_torch()
        x = check_audio(audio)
        t0 = time.perf_counter()
        if x.size < self.mel["n_fft"]:
            return Transcript("", None, Timing(x.size / SAMPLE_RATE, 0.0, 0.0))
        feats, n_audio = self.features(x)
        input_ids, attention = self._prompt_ids(n_audio)
        mask = torch.ones(1, n_audio, dtype=torch.bool, device=self.device)
        dtype = next(self.model.parameters()).dtype
        try:
            with torch.inference_mode():
                out = self.model.generate(
                    input_ids=input_ids,
                    attention_mask=attention,
                    input_features=feats.to(self.device, dtype=dtype),
                    input_features_mask=mask,
                    max_new_tokens=self.max_new_tokens,
                    do_sample=False,
                    num_beams=1,
                )
        except (RuntimeError, ValueError) as exc:
            raise RecognizerError(f"Granite Speech generation failed: {exc}") from None
        new = out[0, input_ids.shape[1] :]
        text = normalize(self.tokenizer.decode(new, skip_special_tokens=True))
        dt = time.perf_counter() - t0
        return Transcript(text, None, Timing(x.size / SAMPLE_RATE, dt, dt))

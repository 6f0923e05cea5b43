"""Errors of the speech front end: one base class, one subclass per kind of bad input."""

from __future__ import annotations

__all__ = [
    "AsrError",
    "AudioDecodeError",
    "AudioFormatError",
    "BackendUnavailableError",
    "BadChunkError",
    "CheckpointError",
    "DomainTextError",
    "EndpointerConfigError",
    "LanguageModelError",
    "PronunciationError",
    "RecognizerError",
    "SourceError",
]


class AsrError(Exception):
    """Base class of every error raised by ``robostar_asr``."""


class AudioFormatError(AsrError, ValueError):
    """Audio samples with a bad shape, dtype, rate or non-finite values."""


class AudioDecodeError(AsrError):
    """An audio file that is missing, corrupted, truncated or of an unknown format."""


class BadChunkError(AsrError, ValueError):
    """A streamed audio chunk (robostar_msgs/AudioChunk) that violates its contract."""


class EndpointerConfigError(AsrError, ValueError):
    """An endpointer (voice-activity) configuration value out of range."""


class LanguageModelError(AsrError, ValueError):
    """Bad input to the n-gram language model builder (empty corpus, bad order...)."""


class PronunciationError(AsrError):
    """A word for which no pronunciation could be found or generated."""


class DomainTextError(AsrError, ValueError):
    """A domain text (sentences + words for the adapted LM) that is missing or malformed."""


class RecognizerError(AsrError):
    """A recogniser that failed to decode or was used in the wrong state."""


class BackendUnavailableError(RecognizerError):
    """An optional backend dependency (transformers, torch, sounddevice...) is not installed."""


class CheckpointError(RecognizerError):
    """A local model checkpoint directory that is missing or incomplete."""


class SourceError(AsrError):
    """An audio source (file, topic, microphone) that cannot be opened or read."""

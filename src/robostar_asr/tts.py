"""Test speech: sentences spoken by Debian's espeak-ng, converted to 16 kHz mono with sox.

Used by the WER benchmark and the tests (``apt-get install espeak-ng sox``). The speech is
synthetic: a lower bound on how hard real speakers are. The same text gives the same samples
on every run (espeak-ng is deterministic; sox runs with repeatable dither).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from robostar_asr.exceptions import BackendUnavailableError

__all__ = ["espeak_available", "espeak_wav"]


def espeak_available() -> bool:
    """True if both espeak-ng and sox are on PATH."""
    return shutil.which("espeak-ng") is not None and shutil.which("sox") is not None


def espeak_wav(
    text: str,
    path: str | Path,
    *,
    voice: str = "en-us",
    words_per_minute: int = 160,
    pitch: int = 50,
) -> Path:
    """Speak ``text`` into a 16 kHz mono 16-bit WAV at ``path`` (returned).

    Args:
        voice: espeak-ng voice name.
        words_per_minute: speaking rate (espeak-ng ``-s``).
        pitch: 0-99 (espeak-ng ``-p``).
    """
    if not espeak_available():
        raise BackendUnavailableError(
            "espeak-ng and sox are needed (apt-get install espeak-ng sox)"
        )
    path = Path(path)
    raw = path.with_suffix(".espeak.wav")
    subprocess.run(
        ["espeak-ng", "-v", voice, "-s", str(words_per_minute), "-p", str(pitch),
         "-w", str(raw), text],
        check=True, capture_output=True,
    )  # fmt: skip
    # -R: sox dithers when it resamples to 16 bits, with a fresh random seed per call unless
    # told to be repeatable; without it the same sentence gave different audio (and WERs
    # 0.24-0.29 on the same 50 sentences) from run to run.
    subprocess.run(
        ["sox", "-R", str(raw), "-r", "16000", "-c", "1", "-b", "16", str(path)],
        check=True, capture_output=True,
    )  # fmt: skip
    raw.unlink(missing_ok=True)
    return path

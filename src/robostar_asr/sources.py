"""Audio sources, all yielding float32 mono 16 kHz chunks: files, topic chunks, microphone.

- ``FileSource``: a WAV/FLAC file read block by block (bounded memory), optionally paced in
  real time (to simulate a live stream);
- ``ChunkDecoder``: validates and converts the fields of robostar_msgs/AudioChunk
  (``sample_rate``, ``channels``, interleaved int16 ``samples``); a change of rate or
  channel count mid-stream restarts its resampler;
- ``MicrophoneSource``: live capture through ``sounddevice`` (optional extra
  ``robostar[mic]``, imported only when used), with a bounded queue that drops the oldest
  chunk when the consumer falls behind (counted in ``dropped``).
"""

from __future__ import annotations

import queue
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from robostar_asr.audio import SAMPLE_RATE, StreamResampler, int16_to_float, iter_file_blocks
from robostar_asr.exceptions import BackendUnavailableError, BadChunkError, SourceError

__all__ = ["ChunkDecoder", "FileSource", "MicrophoneSource"]

MAX_CHUNK_RATE = 384_000  # highest accepted sample rate [Hz]
MAX_CHANNELS = 32


class FileSource:
    """Iterate over an audio file as float32 mono 16 kHz chunks of ``chunk_s`` [s].

    Args:
        realtime: sleep so that chunks come out no faster than real time.
    """

    def __init__(self, path: str | Path, *, chunk_s: float = 0.1, realtime: bool = False):
        self.path = Path(path)
        if not chunk_s > 0:
            raise SourceError(f"chunk_s must be > 0 [s], got {chunk_s!r}")
        self.chunk_s = chunk_s
        self.realtime = realtime

    def __iter__(self) -> Iterator[np.ndarray]:
        t0 = time.perf_counter()
        n_out = 0
        for block in iter_file_blocks(self.path, block_s=self.chunk_s):
            n_out += block.size
            if self.realtime:
                delay = t0 + n_out / SAMPLE_RATE - time.perf_counter()
                if delay > 0:
                    time.sleep(delay)
            yield block


class ChunkDecoder:
    """robostar_msgs/AudioChunk fields -> float32 mono 16 kHz samples, validated."""

    def __init__(self) -> None:
        self._format: tuple[int, int] | None = None
        self._resampler: StreamResampler | None = None

    def decode(self, sample_rate: int, channels: int, samples: Any) -> np.ndarray:
        """Convert one chunk; raise ``BadChunkError`` naming the bad field.

        Bad: rate 0 or above 384 kHz, channels 0 or above 32, a sample count that is not
        a multiple of ``channels``. An empty chunk gives an empty array.
        """
        if not 0 < int(sample_rate) <= MAX_CHUNK_RATE:
            raise BadChunkError(f"sample_rate must be in 1..{MAX_CHUNK_RATE} Hz, got {sample_rate}")
        if not 0 < int(channels) <= MAX_CHANNELS:
            raise BadChunkError(f"channels must be in 1..{MAX_CHANNELS}, got {channels}")
        x = np.asarray(samples)
        if x.dtype != np.int16:
            if x.size and not np.issubdtype(x.dtype, np.integer):
                raise BadChunkError(f"samples must be int16 PCM, got dtype {x.dtype}")
            if x.size and (x.min() < -32768 or x.max() > 32767):
                raise BadChunkError("samples out of the int16 range")
            x = x.astype(np.int16)
        if x.ndim != 1:
            raise BadChunkError(f"samples must be a flat interleaved array, got shape {x.shape}")
        if x.size % int(channels):
            raise BadChunkError(
                f"sample count {x.size} is not a multiple of channels={int(channels)}"
            )
        fmt = (int(sample_rate), int(channels))
        head = np.zeros(0, dtype=np.float32)
        if fmt != self._format:
            if self._resampler is not None:
                head = self._resampler.flush()
            self._format = fmt
            self._resampler = StreamResampler(fmt[0], SAMPLE_RATE)
        mono = int16_to_float(x).reshape(-1, fmt[1]).mean(axis=1, dtype=np.float64)
        assert self._resampler is not None
        out = self._resampler.push(mono.astype(np.float32))
        return np.concatenate([head, out]) if head.size else out

    def flush(self) -> np.ndarray:
        """The resampler's remaining output at the end of a stream."""
        if self._resampler is None:
            return np.zeros(0, dtype=np.float32)
        return self._resampler.flush()


class MicrophoneSource:
    """Live microphone capture (``sounddevice``) as float32 mono 16 kHz chunks.

    Use as a context manager, then iterate. Args: ``device`` (sounddevice name or index,
    None = default input), ``chunk_s`` [s], ``queue_chunks`` (bounded backlog).
    """

    def __init__(
        self, *, device: str | int | None = None, chunk_s: float = 0.1, queue_chunks: int = 50
    ) -> None:
        try:
            import sounddevice as sd
        except (ImportError, OSError) as exc:
            raise BackendUnavailableError(
                f"microphone input needs the optional 'sounddevice' package ({exc}); "
                "pip install 'robostar[mic]'"
            ) from None
        self._sd = sd
        self.device = device
        self.chunk_s = chunk_s
        self._queue: queue.Queue[np.ndarray] = queue.Queue(maxsize=queue_chunks)
        self._stream: Any = None
        self.dropped = 0
        try:
            info = sd.query_devices(device, "input")
        except (ValueError, sd.PortAudioError) as exc:
            raise SourceError(f"no input device {device!r}: {exc}") from None
        self.device_rate = int(info["default_samplerate"])
        self._resampler = StreamResampler(self.device_rate, SAMPLE_RATE)

    def _callback(self, indata: np.ndarray, frames: int, time_info: Any, status: Any) -> None:
        mono = indata.mean(axis=1).astype(np.float32)
        try:
            self._queue.put_nowait(mono)
        except queue.Full:
            self._queue.get_nowait()
            self.dropped += 1
            self._queue.put_nowait(mono)

    def __enter__(self) -> MicrophoneSource:
        self._stream = self._sd.InputStream(
            device=self.device,
            channels=1,
            samplerate=self.device_rate,
            dtype="float32",
            blocksize=max(1, round(self.chunk_s * self.device_rate)),
            callback=self._callback,
        )
        self._stream.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._stream is not None:
            self._stream.stop()
            self._stream.close()
            self._stream = None

    def __iter__(self) -> Iterator[np.ndarray]:
        if self._stream is None:
            raise SourceError("MicrophoneSource must be entered (with ...) before iterating")
        while self._stream is not None:
            try:
                block = self._queue.get(timeout=1.0)
            except queue.Empty:
                continue
            out = self._resampler.push(block)
            if out.size:
                yield out

"""The SynthSign npz cache is written atomically and a damaged one is rebuilt."""

from __future__ import annotations

from pathlib import Path

from robostar_data.synth import SynthSign


def test_damaged_cache_is_rebuilt_not_fatal(tmp_path: Path) -> None:
    first = SynthSign.cached(tmp_path, seed=3, n_sentences=60)
    [path] = list(tmp_path.glob("synthsign_3_*.npz"))
    assert not list(tmp_path.glob(".*.tmp.npz"))  # no temp file left behind
    path.write_bytes(path.read_bytes()[:100])  # truncated, as a crashed writer would leave
    again = SynthSign.cached(tmp_path, seed=3, n_sentences=60)
    for s in ("train", "test"):
        assert [m.data.shape for m in again.split(s)] == [m.data.shape for m in first.split(s)]
    assert SynthSign(seed=3, n_sentences=60).load_cache(path)  # the rebuilt file is whole

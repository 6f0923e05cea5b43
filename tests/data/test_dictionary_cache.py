import numpy as np
import pytest

from robostar_core.motion import Motion
from robostar_data import CorruptFileError, MissingFileError
from robostar_data.dictionary import load_dictionary, write_dictionary
from robostar_data.motion_file import read_motion_file, write_motion_file


def _m(n, seed, **kw):
    return Motion(np.random.default_rng(seed).normal(size=(n, 133)), **kw)


def test_dictionary_round_trip(tmp_path):
    entries = {"apple": [_m(5, 0), _m(7, 1, fps=30)], "go": [_m(4, 2)]}
    write_dictionary(tmp_path, entries)
    back = load_dictionary(tmp_path)
    assert sorted(back) == ["apple", "go"]
    assert [m.n_frames for m in back["apple"]] == [5, 7]
    assert back["apple"][1].fps == 30 and back["apple"][0].text == "apple"
    np.testing.assert_array_equal(back["go"][0].data, entries["go"][0].data)


def test_dictionary_bad_clip(tmp_path):
    write_dictionary(tmp_path, {"apple": [_m(5, 0)]})
    np.savez(tmp_path / "apple" / "001.npz", data=np.zeros((3, 120)), fps=24.0)
    with pytest.raises(CorruptFileError, match=r"001\.npz"):
        load_dictionary(tmp_path)
    skipped = []
    d = load_dictionary(tmp_path, on_error="skip", skipped=skipped)
    assert len(d["apple"]) == 1 and "001.npz" in skipped[0][0]
    with pytest.raises(MissingFileError):
        load_dictionary(tmp_path / "nope")


def test_motion_cache_round_trip(tmp_path):
    ms = [_m(5, 0, text="a b", name="x"), _m(3, 1, fps=30, text="c", name="y")]
    back = read_motion_file(write_motion_file(tmp_path / "c.npz", ms))
    assert back == ms
    (tmp_path / "bad.npz").write_bytes(b"junk")
    with pytest.raises(CorruptFileError, match=r"bad\.npz"):
        read_motion_file(tmp_path / "bad.npz")

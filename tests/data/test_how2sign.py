import csv
import pickle

import numpy as np
import pytest

from robostar_core.motion import Motion
from robostar_data import (
    CorruptFileError,
    MissingAnnotationError,
    MissingFileError,
    UnknownSplitError,
)
from robostar_data.how2sign import (
    LoadReport,
    default_csv_path,
    load_split,
    read_annotations,
    subsample_indices,
    write_split,
)

RNG = np.random.default_rng(0)


def _frame(rng):
    return {
        "smplx_root_pose": rng.normal(size=3).astype(np.float32),
        "smplx_body_pose": rng.normal(size=63).astype(np.float32),
        "smplx_lhand_pose": rng.normal(size=45).astype(np.float32),
        "smplx_rhand_pose": rng.normal(size=45).astype(np.float32),
        "smplx_jaw_pose": rng.normal(size=3).astype(np.float32),
        "smplx_shape": rng.normal(size=10).astype(np.float32),
        "smplx_expr": rng.normal(size=10).astype(np.float32),
    }


def _write_release(root, split, clips, *, extra_rows=(), delimiter=","):
    """Write a tiny tree in SOKE's exact layout: clips = [(name, text, n_frames, fps, dur)]."""
    rng = np.random.default_rng(1)
    frames = {}
    for name, _text, n, _fps, _dur in clips:
        folder = root / split / "poses" / name
        folder.mkdir(parents=True)
        frames[name] = []
        for i in range(n):
            fr = _frame(rng)
            frames[name].append(fr)
            with open(folder / f"{name}_{i}_3D.pkl", "wb") as f:
                pickle.dump(fr, f)
    path = default_csv_path(root, split)
    path.parent.mkdir(parents=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f, delimiter=delimiter)
        w.writerow(
            ["VIDEO_NAME", "SENTENCE_NAME", "START_REALIGNED", "END_REALIGNED", "SENTENCE", "fps"]
        )
        for name, text, _n, fps, dur in [*clips, *extra_rows]:
            w.writerow(["vid", name, 1.5, 1.5 + dur, text, fps])
    return frames


def test_loads_real_layout_and_maps_to_133(tmp_path):
    frames = _write_release(tmp_path, "val", [("clipA-rgb_front", "Hello there.", 12, 24, 0.5)])
    (m,) = load_split(tmp_path, "val")
    assert isinstance(m, Motion) and m.name == "clipA-rgb_front" and m.text == "Hello there."
    assert m.fps == 24 and m.n_frames == 12
    f3 = frames["clipA-rgb_front"][3]
    np.testing.assert_allclose(m.data[3, 0:30], f3["smplx_body_pose"][33:63])  # joints 12-21
    np.testing.assert_allclose(m.data[3, 30:75], f3["smplx_lhand_pose"])
    np.testing.assert_allclose(m.data[3, 75:120], f3["smplx_rhand_pose"])
    np.testing.assert_allclose(m.data[3, 120:123], f3["smplx_jaw_pose"])
    np.testing.assert_allclose(m.data[3, 123:133], f3["smplx_expr"])


def test_subsampling_to_24_fps_and_30s_filter(tmp_path):
    frames = _write_release(
        tmp_path,
        "train",
        [("fast", "a", 30, 30, 1.0), ("long", "b", 10, 24, 30.0), ("tiny", "c", 3, 24, 0.1)],
    )
    report = LoadReport()
    (m,) = load_split(tmp_path, "train", report=report)
    assert m.name == "fast" and m.fps == 24 and m.n_frames == 24
    keep = subsample_indices(30, 30)
    np.testing.assert_array_equal(keep, np.floor(np.arange(24) * 30 / 24).astype(int))
    np.testing.assert_allclose(m.data[5, 30:75], frames["fast"][keep[5]]["smplx_lhand_pose"])
    assert report.too_long == ["long"] and report.too_short == ["tiny"]
    assert report.loaded == ["fast"]


def test_tab_separated_official_csv_without_fps(tmp_path):
    _write_release(tmp_path, "test", [("c1", "x y", 5, 24, 0.2)])
    path = default_csv_path(tmp_path, "test")
    rows = list(csv.reader(path.read_text().splitlines()))
    with open(path, "w", newline="") as f:
        csv.writer(f, delimiter="\t").writerows([r[:-1] for r in rows])
    with pytest.raises(CorruptFileError, match="fps"):
        load_split(tmp_path, "test")
    (m,) = load_split(tmp_path, "test", default_fps=24.0)
    assert m.text == "x y"


def _corrupt_cases(tmp_path):
    _write_release(
        tmp_path,
        "val",
        [("good", "g", 6, 24, 0.3), ("trunc", "t", 6, 24, 0.3), ("nan", "n", 6, 24, 0.3),
         ("dims", "d", 6, 24, 0.3), ("gap", "p", 6, 24, 0.3)],
        extra_rows=[("nofolder", "missing poses", 6, 24, 0.3)],
    )  # fmt: skip
    pose = tmp_path / "val" / "poses"
    data = (pose / "trunc" / "trunc_2_3D.pkl").read_bytes()
    (pose / "trunc" / "trunc_2_3D.pkl").write_bytes(data[: len(data) // 2])
    fr = _frame(RNG)
    fr["smplx_rhand_pose"][4] = np.nan
    (pose / "nan" / "nan_1_3D.pkl").write_bytes(pickle.dumps(fr))
    fr = _frame(RNG)
    fr["smplx_body_pose"] = fr["smplx_body_pose"][:60]
    (pose / "dims" / "dims_0_3D.pkl").write_bytes(pickle.dumps(fr))
    (pose / "gap" / "gap_3_3D.pkl").unlink()


@pytest.mark.parametrize(
    ("bad", "error", "match"),
    [
        ("trunc", CorruptFileError, r"trunc_2_3D\.pkl"),
        ("nan", CorruptFileError, r"nan_1_3D\.pkl.*NaN"),
        ("dims", CorruptFileError, r"dims_0_3D\.pkl.*smplx_body_pose.*60"),
        ("gap", CorruptFileError, r"gap_3_3D\.pkl"),
        ("nofolder", MissingAnnotationError, "nofolder"),
    ],
)
def test_bad_input_raises_named_error_naming_the_file(tmp_path, bad, error, match):
    _corrupt_cases(tmp_path)
    others = {"trunc", "nan", "dims", "gap", "nofolder"} - {bad}
    with pytest.raises(error, match=match):
        load_split(tmp_path, "val", exclude=others)


def test_skip_and_report(tmp_path):
    _corrupt_cases(tmp_path)
    report = LoadReport()
    ms = load_split(tmp_path, "val", on_error="skip", report=report)
    assert [m.name for m in ms] == ["good"]
    assert sorted(n for n, _ in report.skipped) == ["dims", "gap", "nan", "nofolder", "trunc"]
    assert "skipped 5 bad" in report.summary()


def test_folder_without_csv_row(tmp_path):
    _write_release(tmp_path, "val", [("a", "x", 5, 24, 0.2)])
    (tmp_path / "val" / "poses" / "orphan").mkdir()
    with pytest.raises(MissingAnnotationError, match="orphan"):
        load_split(tmp_path, "val")
    report = LoadReport()
    assert len(load_split(tmp_path, "val", on_error="skip", report=report)) == 1
    assert "orphan" in report.skipped[0][0]


def test_bad_csv_and_missing_paths(tmp_path):
    with pytest.raises(UnknownSplitError, match="dev"):
        load_split(tmp_path, "dev")
    with pytest.raises(MissingFileError, match="poses"):
        load_split(tmp_path, "val")
    p = tmp_path / "a.csv"
    p.write_text("SENTENCE_NAME,SENTENCE\nx,y\n")
    with pytest.raises(CorruptFileError, match="START_REALIGNED"):
        read_annotations(p)
    p.write_text("SENTENCE_NAME,SENTENCE,START_REALIGNED,END_REALIGNED,fps\nx,y,abc,1,24\n")
    with pytest.raises(CorruptFileError, match="line 2"):
        read_annotations(p)


def test_writer_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    ms = [
        Motion(
            rng.normal(size=(n, 133)).astype(np.float32), fps=24, text=f"sentence {i}", name=f"s{i}"
        )
        for i, n in enumerate((5, 9))
    ]
    write_split(tmp_path, "train", ms)
    back = load_split(tmp_path, "train")
    assert [m.name for m in back] == ["s0", "s1"]
    for a, b in zip(ms, back, strict=True):
        assert a.text == b.text and a.fps == b.fps
        np.testing.assert_allclose(a.data, b.data)


def test_cached_loading(tmp_path):
    from robostar_data.how2sign import load_split_cached

    _write_release(tmp_path / "h2s", "val", [("c1", "x y", 5, 24, 0.2), ("c2", "z", 7, 30, 0.3)])
    cache = tmp_path / "val.npz"
    first = load_split_cached(tmp_path / "h2s", "val", cache)
    assert cache.is_file()
    second = load_split_cached(tmp_path / "nowhere", "val", cache)  # served from the cache
    assert first == second and [m.n_frames for m in first] == [5, 5]

"""SentenceRetargeter: frame by frame, and each sentence blends from the robot's pose."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from robostar_core.motion import Motion
from robostar_retarget.stream import SentenceRetargeter


class RecordingRetargeter:
    """Returns frame k of a chunk as a pose of value (calls so far); records resets."""

    def __init__(self) -> None:
        self.resets: list[np.ndarray | None] = []
        self.calls = 0

    def reset(self, blend_from=None) -> None:
        self.resets.append(None if blend_from is None else np.array(blend_from))

    def retarget_frames(self, frames: np.ndarray, fps: float):
        assert frames.shape[1:] == (133,) and fps == 24.0
        out = []
        for _ in frames:
            self.calls += 1
            out.append(SimpleNamespace(positions=np.full(2, float(self.calls))))
        return out


def _chunk(n: int) -> Motion:
    return Motion(np.zeros((n, 133), np.float32), fps=24.0)


def test_each_sentence_starts_from_the_measured_pose_else_the_last_reference() -> None:
    rt = RecordingRetargeter()
    s = SentenceRetargeter(rt, ["a", "b"])
    q = s(_chunk(3), first=True)
    assert q.shape == (3, 2) and q[:, 0].tolist() == [1.0, 2.0, 3.0]
    assert rt.resets == [None]  # nothing known yet: the retargeter's own start
    s(_chunk(2), first=False)  # the same sentence continues: no reset
    assert len(rt.resets) == 1 and s.last.tolist() == [5.0, 5.0]
    s(_chunk(1), first=True)  # next sentence, nothing measured: from the last reference
    assert rt.resets[-1].tolist() == [5.0, 5.0]
    assert not s.measure(["a"], np.array([0.1]))  # does not cover every joint: ignored
    assert s.measure(["x", "b", "a"], np.array([9.0, 0.2, 0.1]))  # any order, extra joints
    s(_chunk(1), first=True)
    assert rt.resets[-1].tolist() == [0.1, 0.2]


def test_a_sentence_queued_behind_another_starts_where_the_schedule_ends() -> None:
    """While references of an earlier sentence are still to be played, the measured pose is
    a pose of that sentence, not where the robot will be: the blend starts from the schedule's
    last pose instead (else the controller's ramp-in would delay the whole sentence)."""
    rt = RecordingRetargeter()
    end: list[np.ndarray | None] = [np.array([7.0, 8.0])]
    s = SentenceRetargeter(rt, ["a", "b"], scheduled_end=lambda: end[0])
    s.measure(["a", "b"], np.array([0.1, 0.2]))
    s(_chunk(2), first=True)  # queued behind a sentence ending at (7, 8)
    assert rt.resets[-1].tolist() == [7.0, 8.0]
    end[0] = None  # the robot is idle again: from where it is
    s(_chunk(1), first=True)
    assert rt.resets[-1].tolist() == [0.1, 0.2]

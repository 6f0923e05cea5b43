"""One definition of the pipeline-event states, equal to the message's constants."""

from __future__ import annotations

import pytest

from robostar_core.events import EventState


def test_event_states_are_the_message_constants() -> None:
    msg = pytest.importorskip("robostar_msgs.msg")
    for state in EventState:
        assert getattr(msg.PipelineEvent, state.name) == state.value
    assert [s.name for s in EventState if s.problem] == ["FAILED", "DROPPED"]

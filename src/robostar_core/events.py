"""The states of a pipeline event, one definition for every stage.

A sentence's progress through each stage is published on ``/robostar/events`` as a
``robostar_msgs/PipelineEvent`` (stage, utterance id, state, text, detail). The libraries speak
:class:`EventState`; the nodes copy it into the message's ``state`` field, whose constants have
the same values (``tests/architecture`` checks that they agree).
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["EventState"]


class EventState(IntEnum):
    """Where a sentence is in one stage."""

    QUEUED = 0  # accepted, waiting for the stage
    STARTED = 1  # the stage began working on it
    FINISHED = 2  # done; its output is published
    FAILED = 3  # the stage gave up on it (the detail says why)
    DROPPED = 4  # left out before being performed (full queue, too far behind: lag policy)

    @property
    def problem(self) -> bool:
        """Worth a warning in the log (FAILED, DROPPED)."""
        return self >= EventState.FAILED

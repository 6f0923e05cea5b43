"""robostar_generator node: /robostar/text -> /robostar/sign_tokens (+ /robostar/events).

Thin ROS shell over :class:`robostar_generator.service.GeneratorService` (queue policy) and
:class:`robostar_generator.model.SignGenerator` (the model). Run::

    .venv/bin/python -m robostar_generator.node --ros-args -p checkpoint:=/path/to/gen

Parameters (declared read-only with descriptions and constraints, see ``PARAMETERS``):
    checkpoint (str): generator checkpoint directory; "" = the embedded default model.
    device (str): torch device, "cpu" or "cuda[:n]".
    torch_threads (int): torch CPU threads of this node (1; 0 = torch's default, one per
        core). The graph's nodes share the cores: on this project's 2-core machine with one
        core busy, two threads made the first chunk 226 ms instead of 52 ms (median of 10
        sentences), and in the live graph the first chunk took ~110 ms against ~46 ms alone.
    max_length (int): cap on the finest-scale length L_M [tokens]; 0 = the model's maximum.
    retrieval (bool): serialise dictionary sign cues into the prompt (paper appendix A.2).
    fingerspell (bool): words the sign dictionary lacks (names, numbers) are fingerspelled:
        left out of the model's text and sent with their predicted frames in SignTokens'
        ``spelled_words`` / ``spelled_at_frames`` (``robostar_generator.spelling``); needs a
        checkpoint with a sign dictionary (``retrieval.json``).
    sign_check (bool): every dictionary word of the sentence is signed: a word the generated
        motion leaves out gets its dictionary sign put in (``robostar_generator.sign_check``);
        needs a checkpoint with a sign dictionary. Off by default: it costs DTW-JPE on
        in-grammar sentences and signs some words twice (``docs/model_card.md``).
    sign_check_hold_tokens (int): finest tokens streamed before the check decides (the rest
        goes out with the complete pyramid).
    sign_check_distractors (int), sign_check_tolerance (int): a word counts as signed when at
        most ``tolerance`` of ``distractors`` other dictionary signs match the motion better.
    queue_size (int): sentences allowed to wait (see the service's queue policy).
    max_chars (int): longer sentences are truncated at a word boundary.
    stream (bool): publish the finest scale in chunks while it is generated (every chunk
        carries the complete coarser scales), so the robot starts before the end.
    chunk_tokens (int): finest-scale tokens added per streamed chunk.
    guidance (float): classifier-free guidance scale w (1 = off); < 0 = the checkpoint's value,
        tuned on validation (``scripts/tune_sampling.py``).
    temperature (float): 0 = argmax, > 0 samples; < 0 = the checkpoint's value.
    top_k (int): sample among the k most likely codes (0 = all); < 0 = the checkpoint's value.
    sampling_seed (int): seed of the sampler (< 0 = unseeded).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from rclpy.node import Node
from robostar_msgs.msg import PipelineEvent, SignTokens
from std_msgs.msg import String

from robostar_core import topics as T
from robostar_core.events import EventState
from robostar_core.interfaces import UtteranceTokens, event_msg, pyramid_msg
from robostar_core.params import Param, declare_parameters
from robostar_core.rosmain import log_event, run_node, subscribe_any_publisher
from robostar_generator.service import GeneratorService
from robostar_generator.sign_check import Insertion
from robostar_generator.token_stream import (
    known_word_test,
    model_id,
    override_sampling,
    token_stream,
)

__all__ = ["PARAMETERS", "GeneratorNode", "default_checkpoint", "main"]


def default_checkpoint() -> Path:
    """The embedded default generator checkpoint, verified against its manifest."""
    from robostar_generator.assets import default_generator

    return default_generator()


PARAMETERS: dict[str, Param] = {
    "checkpoint": Param("", "generator checkpoint dir; empty = the embedded default"),
    "device": Param("cpu", "torch device"),
    "torch_threads": Param(1, "torch CPU threads; 0 = torch's default (one per core)", min=0),
    "max_length": Param(0, "cap on L_M [tokens], 0 = none", min=0),
    "retrieval": Param(True, "dictionary sign cues"),
    "fingerspell": Param(True, "fingerspell words the dictionary lacks"),
    "sign_check": Param(False, "put in the signs of words the motion leaves out"),
    "sign_check_hold_tokens": Param(8, "finest tokens streamed before the check", min=0),
    "sign_check_distractors": Param(30, "other signs each word is compared with", min=1),
    "sign_check_tolerance": Param(1, "distractors allowed to match better", min=0),
    "queue_size": Param(8, "sentences allowed to wait", min=1),
    "max_chars": Param(1000, "truncate longer text [characters]", min=1),
    "stream": Param(True, "stream finest-scale chunks"),
    "chunk_tokens": Param(4, "finest tokens per chunk", min=1),
    "guidance": Param(-1.0, "CFG scale, < 0 = checkpoint's"),
    "temperature": Param(-1.0, "< 0 = checkpoint's"),
    "top_k": Param(-1, "< 0 = checkpoint's"),
    "sampling_seed": Param(-1, "< 0 = unseeded"),
}


class GeneratorNode(Node):
    """Subscribe to sentences, publish their token pyramids and pipeline events."""

    def __init__(self) -> None:
        super().__init__("robostar_generator")
        p = declare_parameters(self, PARAMETERS)

        import torch

        from robostar_generator.model import SignGenerator

        if p["torch_threads"] > 0:
            torch.set_num_threads(int(p["torch_threads"]))
        ckpt = Path(p["checkpoint"]) if p["checkpoint"] else default_checkpoint()
        self.generator = SignGenerator.load(ckpt, device=p["device"])
        self.known = known_word_test(self.generator) if p["fingerspell"] else None
        if p["fingerspell"] and self.known is None:
            self.get_logger().warning(f"{ckpt} has no sign dictionary: fingerspelling is off")
        self.check = None
        if p["sign_check"]:
            if getattr(self.generator, "retriever", None) is None:
                self.get_logger().warning(f"{ckpt} has no sign dictionary: the sign check is off")
            else:
                from robostar_generator.sign_check import SignCheck

                self.check = SignCheck(
                    self.generator.tokenizer,
                    self.generator.retriever,
                    hold_tokens=int(p["sign_check_hold_tokens"]),
                    n_distractors=int(p["sign_check_distractors"]),
                    tolerance=int(p["sign_check_tolerance"]),
                )
        if not p["retrieval"]:
            self.generator.retriever = None  # prompts carry no dictionary cues
        self.generator.sampling = override_sampling(
            self.generator.sampling,
            guidance=float(p["guidance"]),
            temperature=float(p["temperature"]),
            top_k=int(p["top_k"]),
            seed=int(p["sampling_seed"]),
        )
        self.model_id = model_id(ckpt)
        self.get_logger().info(
            f"loaded generator {self.model_id} from {ckpt}; {self.generator.sampling}"
        )

        self._pub_tokens = self.create_publisher(
            SignTokens, T.SIGN_TOKENS, T.qos_profile(T.SIGN_TOKENS)
        )
        self._pub_events = self.create_publisher(PipelineEvent, T.EVENTS, T.qos_profile(T.EVENTS))

        def report(inserts: list[Insertion]) -> None:
            if inserts:
                self.get_logger().info(
                    "sign check: put in "
                    + ", ".join(f"{i.key} ({i.tokens} tokens at {i.token})" for i in inserts)
                )

        def stream(text: str) -> Iterator[UtteranceTokens]:
            return token_stream(
                self.generator,
                text,
                max_length=int(p["max_length"]),
                chunk_tokens=int(p["chunk_tokens"]),
                stream=bool(p["stream"]),
                model=self.model_id,
                known=self.known,
                check=self.check,
                on_check=report,
            )

        self.service = GeneratorService(
            stream,
            on_tokens=self._publish_tokens,
            on_event=self._publish_event,
            queue_size=int(p["queue_size"]),
            max_chars=int(p["max_chars"]),
            id_prefix="gen",
        )
        self.service.start()
        # heard from any publisher QoS (say.py's TRANSIENT_LOCAL, ros2 topic pub's VOLATILE, ...)
        subscribe_any_publisher(self, String, T.TEXT, self._on_text, follow_publishers=True)

    def _on_text(self, msg: String) -> None:
        received = self.get_clock().now().nanoseconds * 1e-9  # ROS time [s]
        uid = self.service.submit(msg.data, received=received)
        if uid is not None:
            self.get_logger().info(f"{uid}: queued {msg.data[:80]!r}")

    def _publish_tokens(self, pyr: UtteranceTokens) -> None:
        self._pub_tokens.publish(pyramid_msg(pyr, stamp=self.get_clock().now().to_msg()))

    def _publish_event(self, state: EventState, uid: str, text: str, detail: str) -> None:
        now = self.get_clock().now().to_msg()
        ev = event_msg("generator", state, utterance_id=uid, text=text, detail=detail, stamp=now)
        self._pub_events.publish(ev)
        log_event(self.get_logger(), f"{uid}: {state.name} {detail}", problem=state.problem)

    def destroy_node(self) -> None:
        self.service.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(GeneratorNode, args)


if __name__ == "__main__":
    main()

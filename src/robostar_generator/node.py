"""robostar_generator node: /robostar/text -> /robostar/sign_tokens (+ /robostar/events).

Thin ROS shell over :class:`robostar_generator.service.GeneratorService` (queue policy) and
:class:`robostar_generator.model.SignGenerator` (the model). Run::

    .venv/bin/python -m robostar_generator.node --ros-args -p checkpoint:=/path/to/gen

Parameters (all declared, with descriptions):
    checkpoint (str): generator checkpoint directory; "" = the embedded default model.
    device (str): torch device, "cpu" or "cuda[:n]".
    max_length (int): cap on the finest-scale length L_M [tokens]; 0 = the model's maximum.
    retrieval (bool): serialise dictionary sign cues into the prompt (paper appendix A.2).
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

import hashlib
import itertools
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from robostar_msgs.msg import PipelineEvent, SignTokens
from std_msgs.msg import String

from robostar_core import topics as T
from robostar_core.interfaces import UtteranceTokens, pyramid_msg
from robostar_core.rosmain import log_event, run_node, subscribe_any_publisher
from robostar_generator.service import EventState, GeneratorService

__all__ = ["GeneratorNode", "default_checkpoint", "main", "override_sampling", "token_stream"]


def default_checkpoint() -> Path:
    """The embedded default generator checkpoint, verified against its manifest."""
    from robostar_generator.assets import default_generator

    return default_generator()


def model_id(path: Path) -> str:
    """'<dir name>@<sha256 of generator.json + weights.pt, 12 hex>'."""
    h = hashlib.sha256()
    for f in ("generator.json", "weights.pt"):
        p = path / f
        if p.is_file():
            h.update(p.read_bytes())
    return f"{path.name}@{h.hexdigest()[:12]}"


def override_sampling(
    base: Any, *, guidance: float, temperature: float, top_k: int, seed: int
) -> Any:
    """``base`` (a :class:`~robostar_generator.model.Sampling`) with every non-negative
    node parameter replacing its field (negative = keep the checkpoint's value)."""
    import dataclasses

    changes: dict[str, Any] = {}
    if guidance >= 0:
        changes["guidance"] = guidance
    if temperature >= 0:
        changes["temperature"] = temperature
    if top_k >= 0:
        changes["top_k"] = top_k
    if seed >= 0:
        changes["seed"] = seed
    return dataclasses.replace(base, **changes)


def token_stream(
    generator: Any,
    text: str,
    *,
    max_length: int = 0,
    chunk_tokens: int = 4,
    stream: bool = True,
    model: str = "",
) -> Iterator[UtteranceTokens]:
    """Generate one sentence as a stream of UtteranceTokens (the last one complete).

    Every chunk carries the tokens produced so far: the finest scale ``chunk_tokens`` more each
    time, the coarser scales as far as wavefront decoding has got (complete in the last chunk;
    one chunk with everything if ``stream`` is False).
    A predicted length above ``max_length`` (> 0) is capped: generation restarts with
    ``L_M = max_length`` before any finest-scale token is published.
    """
    cfg = generator.config
    step = chunk_tokens if stream else cfg.max_tokens
    length = None
    while True:
        chunks = generator.generate_stream(text, length=length, chunk_tokens=step)
        first = next(chunks)
        if length is None and 0 < max_length < first.length:
            chunks.close()
            length = max_length
            continue
        break
    L = first.length
    lens = tuple(max(1, math.ceil(L / d)) for d in cfg.divisors)
    parts = ("body", "left_hand", "right_hand")
    finest: dict[str, list[np.ndarray]] = {p: [] for p in parts}
    for chunk in itertools.chain([first], chunks):
        for p in parts:
            finest[p].append(chunk.tokens[p])
        n = sum(len(t) for t in finest["body"])
        coarse = {p: [c[p] for c in chunk.coarse] for p in parts}  # prefixes while streaming
        yield UtteranceTokens(
            divisors=tuple(cfg.divisors),
            scale_lengths=lens,
            tokens={p: np.concatenate(coarse[p] + finest[p]).astype(np.int64) for p in parts},
            vocab_sizes=dict(cfg.vocab_sizes),
            motion_fps=float(cfg.fps),
            frames_per_token=int(generator.tokenizer.factor),
            finest_available=n,
            model_id=model,
            scale_available=(*(len(c) for c in coarse["body"]), n),
        )


class GeneratorNode(Node):
    """Subscribe to sentences, publish their token pyramids and pipeline events."""

    def __init__(self) -> None:
        super().__init__("robostar_generator")
        d = ParameterDescriptor
        self.declare_parameter("checkpoint", "", d(description="generator checkpoint dir"))
        self.declare_parameter("device", "cpu", d(description="torch device"))
        self.declare_parameter("max_length", 0, d(description="cap on L_M [tokens], 0 = none"))
        self.declare_parameter("retrieval", True, d(description="dictionary sign cues"))
        self.declare_parameter("queue_size", 8, d(description="sentences allowed to wait"))
        self.declare_parameter("max_chars", 1000, d(description="truncate longer text"))
        self.declare_parameter("stream", True, d(description="stream finest-scale chunks"))
        self.declare_parameter("chunk_tokens", 4, d(description="finest tokens per chunk"))
        self.declare_parameter("guidance", -1.0, d(description="CFG scale, < 0 = checkpoint's"))
        self.declare_parameter("temperature", -1.0, d(description="< 0 = checkpoint's"))
        self.declare_parameter("top_k", -1, d(description="< 0 = checkpoint's"))
        self.declare_parameter("sampling_seed", -1, d(description="< 0 = unseeded"))
        p = {
            n: self.get_parameter(n).value
            for n in (
                "checkpoint",
                "device",
                "max_length",
                "retrieval",
                "queue_size",
                "max_chars",
                "stream",
                "chunk_tokens",
                "guidance",
                "temperature",
                "top_k",
                "sampling_seed",
            )
        }

        from robostar_generator.model import SignGenerator

        ckpt = Path(p["checkpoint"]) if p["checkpoint"] else default_checkpoint()
        self.generator = SignGenerator.load(ckpt, device=p["device"])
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

        def stream(text: str) -> Iterator[UtteranceTokens]:
            return token_stream(
                self.generator,
                text,
                max_length=int(p["max_length"]),
                chunk_tokens=int(p["chunk_tokens"]),
                stream=bool(p["stream"]),
                model=self.model_id,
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
        subscribe_any_publisher(self, String, T.TEXT, self._on_text)

    def _on_text(self, msg: String) -> None:
        uid = self.service.submit(msg.data)
        if uid is not None:
            self.get_logger().info(f"{uid}: queued {msg.data[:80]!r}")

    def _publish_tokens(self, pyr: UtteranceTokens) -> None:
        self._pub_tokens.publish(pyramid_msg(pyr, stamp=self.get_clock().now().to_msg()))

    def _publish_event(self, state: EventState, uid: str, text: str, detail: str) -> None:
        ev = PipelineEvent(
            utterance_id=uid, stage="generator", state=int(state), text=text, detail=detail
        )
        ev.header.stamp = self.get_clock().now().to_msg()
        self._pub_events.publish(ev)
        log_event(
            self.get_logger(), f"{uid}: {state.name} {detail}", problem=state >= EventState.FAILED
        )

    def destroy_node(self) -> None:
        self.service.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(GeneratorNode, args)


if __name__ == "__main__":
    main()

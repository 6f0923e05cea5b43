"""robostar_retarget node: tokens or motion in, /robostar/joint_reference out.

Thin ROS shell over :class:`robostar_retarget.service.RetargetService`. Subscribes
/robostar/sign_tokens (decoded incrementally with the tokenizer's streaming decoder) and
/robostar/motion (a 133-D clip to play without the generator); publishes the robot joint
references on /robostar/joint_reference at the motion fps, stamped with the time the robot
should be at each pose, the decoded motion on /robostar/motion_decoded, and events.

    .venv/bin/python -m robostar_retarget.node --ros-args -p checkpoint:=/path/to/gen

Parameters:
    checkpoint (str): generator checkpoint dir whose ``tokenizer.pt`` decodes the tokens;
        "" = the embedded default model.
    tokenizer (str): explicit tokenizer checkpoint (overrides ``checkpoint``).
    robot_model (str): robot MJCF; "" = the embedded G1 + Wuji-style hands.
    reference_rate_hz (float): reference rate; 0 = the default motion fps (24).
    lead_s (float): publish each reference this long before its stamp [s] whenever it is
        ready that early (transport to the simulator or the bridge takes ~1-20 ms).
    start_delay_s (float): the least time from scheduling a frame to its stamp [s] (<=
        lead_s): a sentence on an idle robot starts this long after its first frames are
        retarget-ready, and they go out at once (the worker wakes the node; no timer tick
        to wait for). It was lead_s (0.1) until 2026-12-24; 0.03 leaves the first
        reference 20+ ms to reach the controller before it is due.
    gap_s (float): pause between consecutive sentences [s].
    max_buffer_s (float): most motion scheduled ahead [s] (all sentences together); a sentence
        that does not fit whole is refused with a FAILED event before any of it plays.
    token_timeout_s (float): a sentence whose tokens stop before its pyramid is complete (the
        generator died, or its last chunk was lost) is failed after this long without a
        chunk [s]; what was scheduled of it still plays and its buffer is released.
    max_lag_s (float): the latest a sentence may start after its text arrived [s]; a later one
        is dropped with a DROPPED event naming the lag (0 = no bound). Default 8 s: a sentence
        may wait for the one being performed, not for two (:mod:`robostar_retarget.lag`).
    drop (str): ``oldest`` (drop the oldest waiting sentences so the new one fits: the robot
        skips ahead to what is said now) or ``newest`` (refuse the new sentence).
    catch_up_lag_s (float): lag at and below which sentences play at tempo 1.0 [s].
    max_tempo (float): tempo at ``max_lag_s`` (linear in between; 1.0 = never faster); each
        chunk plays at most as fast as the joint-limit table's ``command_velocity`` allows.
    min_gap_s (float): the pause before a sentence played at ``max_tempo`` [s].
    first_frames (int): a sentence's first this many frames are retargeted and scheduled before
        the rest of its first chunk, so its first reference goes out sooner (0 = whole chunk).
    device (str): torch device of the token decoder.
    torch_threads (int): torch CPU threads of the token decoder (1; 0 = torch's default, one
        per core): the graph's nodes share the cores (see the generator node's parameter).
    blend_from_measured (bool): subscribe /joint_states and start each sentence from the
        measured pose (the retargeter blends from it), so the controller's safety ramp-in
        has almost nothing left to do.

Face channels (jaw, expression) have no counterpart on the robot and are dropped by the
retargeter; the decoded motion on /robostar/motion_decoded keeps them.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from rclpy.node import Node
from rclpy.time import Time
from robostar_msgs.msg import MotionClip, PipelineEvent, SignTokens
from sensor_msgs.msg import JointState

from robostar_core import topics as T
from robostar_core.events import EventState
from robostar_core.interfaces import (
    InvalidMessageError,
    event_msg,
    joint_sample_from_msg,
    joint_state_msg,
    motion_clip_msg,
    motion_from_clip_msg,
    pyramid_from_msg,
)
from robostar_core.motion import layout
from robostar_core.params import Param, declare_parameters
from robostar_core.robot import limit_vector
from robostar_core.rosmain import log_event, run_node, subscribe_any_publisher
from robostar_retarget.lag import LagPolicy
from robostar_retarget.schedule import ReferenceScheduler
from robostar_retarget.service import DecodedMotion, RetargetService
from robostar_retarget.stream import SentenceRetargeter, load_stream_decoder

__all__ = ["PARAMETERS", "RetargetNode", "main"]


def _default_generator_checkpoint() -> Path:
    from robostar_generator.assets import default_generator

    return default_generator()


PARAMETERS: dict[str, Param] = {
    "checkpoint": Param("", "generator checkpoint dir (its tokenizer); empty = the default"),
    "tokenizer": Param("", "tokenizer checkpoint (overrides checkpoint)"),
    "robot_model": Param("", "robot MJCF path; empty = the embedded G1 + Wuji hands"),
    "reference_rate_hz": Param(0.0, "0 = motion fps [Hz]", min=0.0),
    "lead_s": Param(0.1, "publish lead [s]", min=0.0),
    "start_delay_s": Param(
        0.03, "least time from scheduling a frame to its stamp; <= lead_s [s]", min=0.0
    ),
    "gap_s": Param(0.3, "pause between sentences [s]", min=0.0),
    "max_buffer_s": Param(300.0, "most motion scheduled ahead [s]", positive=True),
    "token_timeout_s": Param(10.0, "fail a sentence whose tokens stop short [s]", positive=True),
    "max_lag_s": Param(8.0, "drop what would start later after its text [s]; 0 = never", min=0.0),
    "drop": Param(
        "oldest", "lag policy: drop the oldest waiting or the newest", choices=("oldest", "newest")
    ),
    "catch_up_lag_s": Param(1.0, "lag below which the tempo is 1.0 [s]", min=0.0),
    "max_tempo": Param(1.3, "tempo at max_lag_s (joint speeds permitting)", min=1.0, max=3.0),
    "min_gap_s": Param(0.1, "pause before a sentence at max_tempo [s]", min=0.0),
    "corner_margin_m": Param(
        0.01,
        "a faster tempo's step that cuts a corner this close to the other hand takes the "
        "corner frame instead [m]; 0 = off",
        min=0.0,
    ),
    "first_frames": Param(4, "frames retargeted and scheduled first, alone", min=0),
    "device": Param("cpu", "token decoder device"),
    "torch_threads": Param(1, "token decoder CPU threads; 0 = torch's default", min=0),
    "blend_from_measured": Param(
        True, "start each sentence from the measured pose on /joint_states"
    ),
}


class RetargetNode(Node):
    def __init__(self) -> None:
        super().__init__("robostar_retarget")
        p = declare_parameters(self, PARAMETERS)

        from robostar_retarget.retargeter import Retargeter
        from robostar_retarget.robot import load_robot

        model, spec = load_robot(p["robot_model"] or None)
        self.retargeter = Retargeter(spec, model=model)
        warm_s = self.retargeter.warm_up()  # compile/build now, not on the first sentence
        self.joint_names = list(spec.joint_names)
        self.sentences = SentenceRetargeter(
            self.retargeter,
            self.joint_names,
            scheduled_end=lambda: self.service.scheduler.last_pose(),
        )
        self.get_logger().info(
            f"robot: {len(self.joint_names)} joints; face channels are not retargeted "
            f"(solver warm-up {warm_s:.2f} s)"
        )

        self._decoder_factory = self._load_decoder(p)
        rate = float(p["reference_rate_hz"]) or layout.DEFAULT_FPS
        max_lag = float(p["max_lag_s"]) or math.inf
        policy = LagPolicy(
            max_lag_s=max_lag,
            drop=str(p["drop"]),
            catch_up_lag_s=min(float(p["catch_up_lag_s"]), max_lag),
            max_tempo=float(p["max_tempo"]),
            min_gap_s=float(p["min_gap_s"]),
        )
        self.get_logger().info(
            f"lag policy: max_lag_s {policy.max_lag_s:g} (drop {policy.drop}), tempo 1.0 up to "
            f"{policy.catch_up_lag_s:g} s of lag, {policy.max_tempo:g} at max_lag_s"
        )
        self.service = RetargetService(
            retarget=self.sentences,
            decoder_factory=self._decoder_factory,
            scheduler=ReferenceScheduler(
                rate,
                lead=float(p["lead_s"]),
                start_delay=min(float(p["start_delay_s"]), float(p["lead_s"])),
                gap=float(p["gap_s"]),
                max_frames=max(1, round(rate * float(p["max_buffer_s"]))),
                policy=policy,
                speed_limits=limit_vector(self.joint_names, "command_velocity"),
                clearance=self.retargeter.hands_clearance
                if float(p["corner_margin_m"]) > 0
                else None,
                corner_margin=float(p["corner_margin_m"]),
            ),
            on_event=self._publish_event,
            on_decoded=self._publish_decoded,
            clock=self._now,
            token_timeout=float(p["token_timeout_s"]),
            first_frames=int(p["first_frames"]),
            on_scheduled=lambda: self._wake.trigger(),
        )
        # frames already due when the worker schedules them go out at once: the worker wakes
        # the executor, which runs _tick on this node's thread (not at the next timer tick)
        self._wake = self.create_guard_condition(self._tick)
        self.service.start()
        self._pub_ref = self.create_publisher(
            JointState, T.JOINT_REFERENCE, T.qos_profile(T.JOINT_REFERENCE)
        )
        self._pub_decoded = self.create_publisher(
            MotionClip, T.MOTION_DECODED, T.qos_profile(T.MOTION_DECODED)
        )
        self._pub_events = self.create_publisher(PipelineEvent, T.EVENTS, T.qos_profile(T.EVENTS))
        # both inputs are heard from any publisher QoS, each sample once; the generator's
        # tokens (TRANSIENT_LOCAL) reach the first subscription even if discovery is slow
        subscribe_any_publisher(
            self, SignTokens, T.SIGN_TOKENS, self._on_tokens, on_matched=self._on_token_publisher
        )
        subscribe_any_publisher(self, MotionClip, T.MOTION, self._on_motion, follow_publishers=True)
        if p["blend_from_measured"]:
            self.create_subscription(
                JointState, T.JOINT_STATES, self._on_joint_states, T.qos_profile(T.JOINT_STATES)
            )
        self._clips = 0
        self.create_timer(0.5 / rate, self._tick)  # twice the reference rate
        # subscribed from here on; DDS discovery still has to match the generator's publisher
        # ("matched a token publisher" below), its 2 s token history bridges the wait
        self.get_logger().info(f"ready: subscribed to {T.SIGN_TOKENS} and {T.MOTION}")

    def _on_token_publisher(self, n: int) -> None:
        self.get_logger().info(f"{T.SIGN_TOKENS}: matched a token publisher ({n} now)")

    # -- setup ---------------------------------------------------------------------------------
    def _load_decoder(self, p: dict[str, Any]):
        path = Path(p["tokenizer"]) if p["tokenizer"] else None
        if path is None:
            gen = Path(p["checkpoint"]) if p["checkpoint"] else _default_generator_checkpoint()
            path = gen / "tokenizer.pt"
        if not path.exists():
            self.get_logger().error(
                f"no tokenizer at {path}: /robostar/sign_tokens will be rejected "
                "(motion clips on /robostar/motion still play)"
            )
            return None
        if p["torch_threads"] > 0:
            import torch

            torch.set_num_threads(int(p["torch_threads"]))
        factory, self.tokenizer_vocab = load_stream_decoder(path, device=p["device"])
        self.get_logger().info(f"token decoder from {path}")
        return factory

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # -- callbacks -------------------------------------------------------------------------------
    def _on_tokens(self, msg: SignTokens) -> None:
        try:
            pyr = pyramid_from_msg(msg)
            if self._decoder_factory is not None and pyr.vocab_sizes != self.tokenizer_vocab:
                raise InvalidMessageError(
                    f"token vocabularies {pyr.vocab_sizes} do not match the tokenizer's "
                    f"{self.tokenizer_vocab}"
                )
        except InvalidMessageError as e:
            self.get_logger().warn(f"dropped SignTokens {msg.utterance_id[:60]!r}: {e}")
            self._publish_event(
                EventState.FAILED, msg.utterance_id[:60], msg.text[:200], f"invalid tokens: {e}"
            )
            return
        self.service.submit_tokens(pyr)

    def _on_joint_states(self, msg: JointState) -> None:
        """Keep the measured pose (our joint order) to blend the next sentence from."""
        try:
            sample = joint_sample_from_msg(msg)
        except InvalidMessageError:
            return
        self.sentences.measure(sample.names, sample.positions)

    def _on_motion(self, msg: MotionClip) -> None:
        try:
            data, fps = motion_from_clip_msg(msg)
        except InvalidMessageError as e:
            self.get_logger().warn(f"dropped MotionClip {msg.utterance_id[:60]!r}: {e}")
            self._publish_event(
                EventState.FAILED, msg.utterance_id[:60], msg.text[:200], f"invalid clip: {e}"
            )
            return
        self._clips += 1
        uid = msg.utterance_id or f"clip-{self._clips:04d}"
        self.service.submit_motion(uid, msg.text, data, fps)

    def _tick(self) -> None:
        for f in self.service.tick():
            stamp = Time(nanoseconds=int(f.stamp * 1e9)).to_msg()
            self._pub_ref.publish(
                joint_state_msg(
                    self.joint_names,
                    f.positions,
                    f.velocities,
                    stamp=stamp,
                    frame_id=f.utterance_id,
                )
            )

    def _publish_decoded(self, m: DecodedMotion) -> None:
        self._pub_decoded.publish(
            motion_clip_msg(
                m.data,
                m.fps,
                utterance_id=m.utterance_id,
                text=m.text,
                stamp=self.get_clock().now().to_msg(),
            )
        )

    def _publish_event(self, state: EventState, uid: str, text: str, detail: str) -> None:
        now = self.get_clock().now().to_msg()
        ev = event_msg("retarget", state, utterance_id=uid, text=text, detail=detail, stamp=now)
        self._pub_events.publish(ev)
        state = EventState(state)
        log_event(self.get_logger(), f"{uid}: {state.name} {detail}", problem=state.problem)

    def destroy_node(self) -> None:
        self.service.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(RetargetNode, args)


if __name__ == "__main__":
    main()

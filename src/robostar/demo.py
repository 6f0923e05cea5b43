"""RoBoSTAR end to end, offline: a spoken sentence -> a robot signing it in simulation.

What it does (the README's main command, ``make demo``):

1. speaks a sentence with espeak-ng (default: a held-out SynthSign test sentence), or takes
   ``--text`` and skips speech;
2. starts the real node graph (robostar.launch: ASR, generator, retarget, MuJoCo sim,
   recorder) and streams the audio on /robostar/audio; the recogniser uses the acoustic
   model adapted to espeak-ng's voice (``robostar adapt-asr --espeak``, built once, cached);
3. waits until the robot has signed the sentence and settled, stops the graph;
4. reads the bag and writes: a video of the robot beside the generated human skeleton (and
   the ground truth for corpus sentences), the token pyramid and reference-vs-measured joint
   plots, and exports (.pose, SMPL-X npz + How2Sign pickles, robot joints CSV);
5. prints a summary (recognised text, tokens per scale, latencies, tracking errors) and the
   paths, also written to summary.json.

    robostar demo
    robostar demo --text "Where is the library?" --out outputs/demo/lib
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "osmesa")

FPS = 24.0


class Graph:
    """robostar.launch as a child process; its log collected for the summary."""

    def __init__(self, argv: list[str], env: dict[str, str], log_path: Path) -> None:
        self.log_file = log_path.open("w")
        self.lines: list[str] = []
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "robostar.launch", *argv],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
        )
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)
            self.log_file.write(line)
            self.log_file.flush()

    def wait_for(self, pattern: str, timeout: float) -> None:
        t_end = time.monotonic() + timeout
        while not any(re.search(pattern, line) for line in self.lines):
            if self.proc.poll() is not None or time.monotonic() > t_end:
                raise SystemExit(
                    f"demo: the graph did not get ready ({pattern!r}); see {self.log_file.name}"
                )
            time.sleep(0.1)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            self.proc.wait(timeout=30)
        self._t.join(timeout=5)
        self.log_file.close()


def drive(text: str | None, wav: Path | None, timeout: float) -> None:
    """Feed the sentence (text or audio) into the running graph; return when it is signed."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.node import Node
    from robostar_msgs.msg import AudioChunk, PipelineEvent
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from robostar_core import topics as T
    from robostar_core.rosmain import wait_for_subscriber

    rclpy.init()
    node = Node("robostar_demo")
    state = {"finished": False, "failed": "", "moving": time.monotonic()}

    def on_event(ev: PipelineEvent) -> None:
        if ev.state in (PipelineEvent.FAILED, PipelineEvent.DROPPED) and ev.stage != "asr":
            state["failed"] = f"{ev.stage}: {ev.detail}"
        if ev.stage == "retarget" and ev.state == PipelineEvent.FINISHED:
            state["finished"] = True

    def on_joints(js: JointState) -> None:
        if len(js.velocity) and float(np.abs(np.asarray(js.velocity)).max()) > 0.05:
            state["moving"] = time.monotonic()

    node.create_subscription(PipelineEvent, T.EVENTS, on_event, T.qos_profile(T.EVENTS))
    node.create_subscription(JointState, T.JOINT_STATES, on_joints, T.qos_profile(T.JOINT_STATES))
    try:
        if wav is not None:
            from robostar_asr.audio import float_to_int16, load_audio

            pub = node.create_publisher(AudioChunk, T.AUDIO, T.qos_profile(T.AUDIO))
            # VOLATILE audio: chunks sent before the ASR node's subscription matched are lost
            if not wait_for_subscriber(node, pub, T.AUDIO, node_name="robostar_asr", timeout=60):
                raise SystemExit("demo: robostar_asr does not subscribe to /robostar/audio")
            time.sleep(0.5)
            audio = np.concatenate([load_audio(wav), np.zeros(16000, np.float32)])  # + 1 s
            pcm = float_to_int16(audio)
            step = 1600  # 0.1 s chunks, in real time
            t0 = time.monotonic()
            for k in range(0, len(pcm), step):
                msg = AudioChunk(sample_rate=16000, channels=1, samples=pcm[k : k + step].tolist())
                msg.header.stamp = node.get_clock().now().to_msg()
                msg.header.frame_id = "demo"
                pub.publish(msg)
                rclpy.spin_once(node, timeout_sec=0.0)
                time.sleep(max(0.0, t0 + (k + step) / 16000 - time.monotonic()))
        else:
            pub = node.create_publisher(String, T.TEXT, T.qos_profile(T.TEXT))
            if not wait_for_subscriber(
                node, pub, T.TEXT, node_name="robostar_generator", timeout=60
            ):
                raise SystemExit("demo: robostar_generator does not subscribe to /robostar/text")
            pub.publish(String(data=text))
            pub.wait_for_all_acked(Duration(seconds=10))
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end and not state["failed"]:
            rclpy.spin_once(node, timeout_sec=0.05)
            if state["finished"] and time.monotonic() - state["moving"] > 1.0:
                return
        raise SystemExit(f"demo: the sentence was not signed: {state['failed'] or 'timed out'}")
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def stamp(s) -> float:
    return float(s.sec) + 1e-9 * float(s.nanosec)


def analyse(bag: Path, out: Path, *, gt=None, render: bool = True) -> dict:
    """Read the bag; write plots, video and exports; return the summary."""
    from robostar.export import (
        write_joint_csv,
        write_pose,
        write_smplx_npz,
        write_smplx_pkl,
    )
    from robostar.plots import plot_joint_tracking, plot_token_pyramid
    from robostar_core import topics as T
    from robostar_core.bag import read_bag
    from robostar_core.interfaces import pyramid_from_msg
    from robostar_core.motion import Motion
    from robostar_sim.metrics import execution_metrics
    from robostar_sim.model import build_sim_model, default_model_path

    by: dict[str, list] = {}
    for m in read_bag(bag):
        by.setdefault(m.topic, []).append(m)
    texts = [m.message.data for m in by.get(T.TEXT, [])]
    tokens = [m.message for m in by.get(T.SIGN_TOKENS, []) if m.message.complete]
    clips = [m.message for m in by.get(T.MOTION_DECODED, [])]
    if not (texts and tokens and clips):
        raise SystemExit(f"demo: the bag lacks text/tokens/motion: {sorted(by)}")
    st, clip = tokens[-1], clips[-1]
    pyr = pyramid_from_msg(st)
    motion = Motion(
        np.asarray(clip.data, np.float32).reshape(clip.num_frames, 133),
        fps=float(clip.fps),
        text=clip.text,
        name="generated",
    )
    refs = [
        m.message for m in by[T.JOINT_REFERENCE] if m.message.header.frame_id == st.utterance_id
    ]
    names = list(refs[0].name)
    t_ref = np.array([stamp(r.header.stamp) for r in refs])
    q_ref = np.array([r.position for r in refs])
    js = [m.message for m in by[T.JOINT_STATES]]
    order = [list(js[0].name).index(n) for n in names]
    t_meas = np.array([stamp(j.header.stamp) for j in js])
    q_meas = np.array([np.asarray(j.position)[order] for j in js])
    t_ref_rx = np.array(
        [
            m.timestamp_ns * 1e-9
            for m in by[T.JOINT_REFERENCE]
            if m.message.header.frame_id == st.utterance_id
        ]
    )  # receive times
    lag, q_exec = align_execution(t_ref, q_ref, t_meas, q_meas)

    sim_model = build_sim_model(default_model_path())
    em = execution_metrics(sim_model, names, q_ref, q_exec)
    events = [m.message for m in by.get(T.EVENTS, [])]

    def ev_time(stage: str, state: int) -> float | None:
        ts = [stamp(e.header.stamp) for e in events if e.stage == stage and e.state == state]
        return ts[0] if ts else None

    t_text = ev_time("asr", 2) or ev_time("generator", 0)
    t_gen = ev_time("generator", 2)
    moved = np.flatnonzero(np.abs(q_meas - q_meas[0]).max(axis=1) > 0.01)
    lat = {
        "text_to_tokens_s": None if t_text is None or t_gen is None else t_gen - t_text,
        "text_to_first_reference_s": None if t_text is None else float(t_ref_rx[0]) - t_text,
        "execution_lag_s": lag,
        "text_to_first_motion_s": (
            None if t_text is None or not len(moved) else float(t_meas[moved[0]]) - t_text
        ),
    }
    asr_detail = [e.detail for e in events if e.stage == "asr" and e.state == 2]
    files = {
        "bag": bag,
        "token_pyramid_png": plot_token_pyramid(pyr, out / "token_pyramid.png"),
        "joint_tracking_png": plot_joint_tracking(
            names, t_ref, q_ref, t_meas, q_meas, out / "joint_tracking.png"
        ),
        "pose": write_pose(motion, out / "motion.pose"),
        "smplx_npz": write_smplx_npz(motion, out / "motion_smplx.npz"),
        "smplx_pkl_csv": write_smplx_pkl(motion, out / "how2sign_layout", split="test"),
        "robot_csv": write_joint_csv(names, q_ref, FPS, out / "robot_reference.csv"),
        "robot_measured_csv": write_joint_csv(names, q_exec, FPS, out / "robot_measured.csv"),
    }
    if render:
        from robostar_sim.render import render_model

        drawn = render_model()  # the G1's meshes where installed (make setup does)
        files["video"] = render_video(drawn, names, q_exec, motion, gt, out / "robot.mp4")
        files["pose_and_robot_png"] = pose_and_robot(
            files["pose"], drawn, names, q_exec, out / "pose_and_robot.png", text=clip.text
        )
    return {
        "recognised_text": texts[-1],
        "asr": asr_detail[-1] if asr_detail else "",
        "utterance_id": st.utterance_id,
        "model_id": st.model_id,
        "tokens_per_scale": dict(
            zip([f"d={d}" for d in pyr.divisors], pyr.scale_lengths, strict=True)
        ),
        "motion_frames": int(clip.num_frames),
        "motion_seconds": round(clip.num_frames / float(clip.fps), 2),
        "latency": {k: None if v is None else round(v, 3) for k, v in lat.items()},
        "tracking": {k: round(float(v), 3) for k, v in vars(em).items()},
        "files": {k: str(v) for k, v in files.items()},
    }


def align_execution(
    t_ref: np.ndarray,
    q_ref: np.ndarray,
    t_meas: np.ndarray,
    q_meas: np.ndarray,
    max_lag: float = 5.0,
) -> tuple[float, np.ndarray]:
    """The measured poses at the reference stamps, shifted by the lag that fits best.

    The follower plays a sentence a little behind its stamps (interpolation delay) and, after
    a long velocity-limited ramp-in to the first frame, later still; comparing reference k
    with the pose at stamp k would score that delay, not the tracking. Returns (lag [s],
    executed (T_r, n) [rad]) for the lag in [0, max_lag] with the lowest joint MAE.
    """

    def at(lag: float) -> np.ndarray:
        return np.stack(
            [np.interp(t_ref + lag, t_meas, q_meas[:, i]) for i in range(q_ref.shape[1])], 1
        )

    lags = np.arange(0.0, max_lag, 1.0 / 48.0)
    errs = [float(np.abs(at(lag) - q_ref).mean()) for lag in lags]
    best = float(lags[int(np.argmin(errs))])
    return round(best, 3), at(best)


def pose_and_robot(pose: Path, sim_model, names, q, path: Path, *, text: str = "") -> Path:
    """The exported .pose file drawn by pose-format's own visualizer beside the simulated robot,
    at the frame where the robot moves fastest (both are one frame per motion frame)."""
    from robostar.plots import plot_side_by_side, pose_file_frame
    from robostar_sim.render import robot_frames

    n = len(q)
    speed = np.r_[0.0, np.abs(np.diff(q, axis=0)).sum(axis=1)]
    k = int(np.argmax(speed[: max(1, n - 1)])) if n > 2 else 0
    drawn = pose_file_frame(pose, min(k, n - 1))
    [robot] = robot_frames(sim_model, names, q[k : k + 1], width=480, height=480)
    return plot_side_by_side(
        [drawn, robot],
        ["motion.pose (pose-format PoseVisualizer)", "simulated G1 (MuJoCo)"],
        path,
        suptitle=f"frame {k} of {text[:60]!r}",
    )


def render_video(sim_model, names, q, motion, gt, path: Path) -> Path:
    """The executed robot motion beside the generated (and ground-truth) human skeleton."""
    from robostar_core.motion.fk import BuiltinSkeleton
    from robostar_core.motion.skeleton_rest import SMPLX_PARENTS
    from robostar_sim.render import render_trajectory, skeleton_panel

    sk = BuiltinSkeleton()
    T = len(q)
    gen = sk.forward(motion.data).positions[:T]
    panels = [skeleton_panel(gen, SMPLX_PARENTS, width=360, height=480, title="generated")]
    if gt is not None:
        g = sk.forward(gt.data).positions
        idx = np.minimum(np.arange(T), len(g) - 1)
        panels.append(
            skeleton_panel(g[idx], SMPLX_PARENTS, width=360, height=480, title="ground truth")
        )
    n = min(len(p) for p in panels)
    human = np.concatenate([p[:n] for p in panels], axis=2)
    return render_trajectory(sim_model, names, q[:n], FPS, path, width=480, height=480, human=human)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--text", default=None, help="sign this text (skip speech and ASR)")
    ap.add_argument(
        "--sentence",
        default=None,
        help="speak this sentence (default: the first SynthSign test sentence)",
    )
    ap.add_argument("--checkpoint", default="", help="generator checkpoint (default: embedded)")
    ap.add_argument("--out", type=Path, default=None, help="output folder")
    ap.add_argument("--no-render", action="store_true", help="skip the video")
    ap.add_argument("--timeout", type=float, default=240.0, help="[s] for the sentence")
    args = ap.parse_args(argv)
    t_start = time.monotonic()
    out = (args.out or Path("outputs") / "demo" / time.strftime("%Y%m%d-%H%M%S")).resolve()
    out.mkdir(parents=True, exist_ok=True)

    gt = None
    wav = None
    text = args.text
    if text is None:
        from robostar_asr.tts import espeak_wav
        from robostar_data.synth import SynthSign

        corpus = SynthSign(seed=0)
        sentence = args.sentence or corpus.sentences("test")[0]
        if args.sentence is None:
            gt = corpus.split("test")[0]
        wav = espeak_wav(sentence, out / "speech.wav")
        print(f"demo: spoke {sentence!r} -> {wav}", flush=True)

    env = dict(os.environ, PYTHONUNBUFFERED="1")
    env["ROS_DOMAIN_ID"] = env.get("ROS_DOMAIN_ID") or str(random.randint(100, 199))
    bag = out / "bag"
    launch = ["--record", str(bag), "--input", "speech" if wav else "text"]
    if wav is not None:  # the demo's speaker is espeak-ng: the recogniser adapted to its voice
        from robostar.adapt_asr import espeak_speaker_model_or_none

        if (hmm := espeak_speaker_model_or_none()) is not None:
            launch += ["-p", f"asr.hmm={hmm}"]
        else:
            print("demo: no espeak-ng acoustic model (make setup installs sphinxtrain)")
    if args.checkpoint:
        launch += [
            "-p",
            f"generator.checkpoint={args.checkpoint}",
            "-p",
            f"retarget.checkpoint={args.checkpoint}",
        ]
    os.environ.update(ROS_DOMAIN_ID=env["ROS_DOMAIN_ID"], ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    graph = Graph(launch, env, out / "graph.log")
    try:
        graph.wait_for("loaded generator", 300)
        graph.wait_for("token decoder from", 300)
        if wav is not None:
            graph.wait_for("recogniser ready", 300)
        print("demo: graph ready; signing...", flush=True)
        drive(text, wav, args.timeout)
    finally:
        graph.stop()
    summary = analyse(bag, out, gt=gt, render=not args.no_render)
    summary["wall_time_s"] = round(time.monotonic() - t_start, 1)
    if wav is not None:
        summary["spoken_text"] = sentence
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))
    print(f"demo: everything is in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

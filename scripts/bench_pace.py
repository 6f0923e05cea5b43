#!/usr/bin/env python3
"""Keeping up with a speaker: sentences at a speaker's pace through the running graph.

Starts the graph with scripts/launch.py (simulated G1) and feeds it one sentence every
``--interval`` seconds (uniform +- ``--jitter``) for ``--duration`` seconds: typed on
/robostar/text (``--via text``: a plain RELIABLE / VOLATILE publisher) or spoken by espeak-ng
and streamed in real time as 0.1 s chunks on /robostar/audio through the ASR node
(``--via asr``; launch.py --input speech). Sentences are SynthSign test sentences (``--split
val`` for validation ones; what the default model and the ASR's domain language model know).
It follows /robostar/text, /robostar/events, /robostar/joint_reference and /joint_states and
prints one JSON object:

- ``sentences``: published (spoken), heard (a /robostar/text message), ``signed`` (retarget
  FINISHED), ``dropped`` by stage and reason (digits masked), ``failed``, ``unaccounted``
  (heard but neither signed, dropped nor failed by the end: must be 0), ``crashes``;
- ``lag_s``: text on /robostar/text -> its first joint reference received, p50 / p95 / max
  over signed sentences (the lag policy bounds when a reference is *due*: ``max_lag_s``);
- ``tempo``: per signed sentence, the tempo the retargeter reported (its FINISHED event),
  a histogram and the highest;
- ``tracking``: joint MAE of /joint_states against the reference interpolated at the same
  stamp [rad], for sentences played at tempo 1.0 and at the highest tempi (>= ``--fast``), and
  their ratio,
  and per part (arms: the G1's joints; hands: the fingers), the peak measured |velocity| over
  the joint's vendor ``velocity`` limit (and the share of /joint_states samples in which any
  joint of the part is over it) and the peak reference speed over the
  ``command_velocity`` the simulator clamps references to (the joint-limit table), each with
  the joint that reached it.

Examples::

    .venv/bin/python scripts/bench_pace.py                       # 3 min, one every 2.5 s
    .venv/bin/python scripts/bench_pace.py --via asr --duration 180
    .venv/bin/python scripts/bench_pace.py --quick               # 30 s smoke run
    .venv/bin/python scripts/bench_pace.py -p retarget.max_lag_s=4 -p retarget.drop=newest
"""

from __future__ import annotations

import argparse
import json
import random
import re
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

from graph_harness import (  # noqa: E402
    BackgroundSpin,
    LaunchedGraph,
    add_graph_arguments,
    write_outputs,
)

from robostar_core import topics as T  # noqa: E402
from robostar_core.events import EventState  # noqa: E402


def corpus_sentences(n: int, seed: int, split: str = "test") -> list[str]:
    """``n`` SynthSign sentences of ``split`` (cycled), shuffled with ``seed``."""
    from robostar_data.synth import SynthSign

    texts = [s.text for s in SynthSign(0).sentence_objects(split)]
    random.Random(seed).shuffle(texts)
    return [texts[i % len(texts)] for i in range(n)]


class Tracker:
    """Everything the bench listens to (callbacks run in the spinning thread)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.texts: list[tuple[float, str]] = []  # (receive time, text) on /robostar/text
        self.queued: dict[str, tuple[str, float]] = {}  # generator uid -> (text, time)
        self.events: dict[str, list[tuple[str, int, str]]] = {}  # uid -> (stage, state, detail)
        self.first_ref: dict[str, float] = {}
        self.refs: list[tuple[float, str, np.ndarray]] = []  # (stamp, uid, positions)
        self.ref_names: list[str] = []
        self.states: list[tuple[float, np.ndarray, np.ndarray]] = []  # (stamp, q, qd)
        self.state_names: list[str] = []
        self.generator_rejects: list[str] = []

    def on_text(self, msg) -> None:
        with self.lock:
            self.texts.append((time.monotonic(), msg.data))

    def on_event(self, ev) -> None:
        with self.lock:
            self.events.setdefault(ev.utterance_id, []).append((ev.stage, ev.state, ev.detail))
            if ev.stage == "generator" and ev.state == EventState.QUEUED:
                self.queued[ev.utterance_id] = (ev.text, time.monotonic())
            elif (
                ev.stage == "generator"
                and ev.state >= EventState.FAILED
                and ev.utterance_id not in self.queued
            ):
                self.generator_rejects.append(re.sub(r"\d+", "N", ev.detail)[:70])

    def on_reference(self, msg) -> None:
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        with self.lock:
            self.first_ref.setdefault(msg.header.frame_id, time.monotonic())
            if not self.ref_names:
                self.ref_names = list(msg.name)
            self.refs.append((stamp, msg.header.frame_id, np.asarray(msg.position)))

    def on_state(self, msg) -> None:
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        with self.lock:
            if not self.state_names:
                self.state_names = list(msg.name)
            self.states.append((stamp, np.asarray(msg.position), np.asarray(msg.velocity)))


def speech_timeline(texts: list[str], starts: list[float], tmp: Path) -> np.ndarray:
    """16 kHz int16 PCM with each sentence spoken by espeak-ng from its start time [s]."""
    from robostar_asr.audio import float_to_int16, load_audio
    from robostar_asr.tts import espeak_wav

    clips = []
    for i, text in enumerate(texts):
        clips.append(load_audio(espeak_wav(text, tmp / f"s{i}.wav")))  # 16 kHz mono
    end = max(s + len(c) / 16000 for s, c in zip(starts, clips, strict=True)) + 3.0
    pcm = (1e-3 * np.random.default_rng(0).standard_normal(int(end * 16000))).astype(np.float32)
    for s, c in zip(starts, clips, strict=True):
        i = int(s * 16000)
        pcm[i : i + len(c)] += c[: len(pcm) - i]
    return float_to_int16(pcm)


def settled(events: list[tuple[str, int, str]]) -> bool:
    """Signed (retarget FINISHED), or failed / dropped by any stage."""
    return any(
        (stage == "retarget" and st == EventState.FINISHED)
        or st in (EventState.FAILED, EventState.DROPPED)
        for stage, st, _ in events
    )


def tempo_of(events: list[tuple[str, int, str]]) -> float | None:
    """The highest tempo the retargeter reported for a sentence (FINISHED, else STARTED)."""
    for stage, state, detail in events:
        if stage == "retarget" and state == EventState.FINISHED:
            m = re.search(r"at tempo ([0-9.]+)(?:-([0-9.]+))?", detail)
            if m:
                return float(m.group(2) or m.group(1))
    for stage, state, detail in events:
        if stage == "retarget" and state == EventState.STARTED:
            m = re.search(r"tempo ([0-9.]+)", detail)
            if m:
                return float(m.group(1))
    return None


def tracking_and_speed(tr: Tracker, tempo: dict[str, float], fast: float) -> dict:
    """Joint MAE against the interpolated reference and peak speeds, by tempo group."""
    from robostar_core.robot import limit_vector

    if not tr.refs or not tr.states:
        return {}
    names = [n for n in tr.ref_names if n in tr.state_names]
    ref_idx = [tr.ref_names.index(n) for n in names]
    st_idx = [tr.state_names.index(n) for n in names]
    vendor = limit_vector(names, "velocity")
    command = limit_vector(names, "command_velocity")
    by_uid: dict[str, list[tuple[float, np.ndarray]]] = {}
    for stamp, uid, q in tr.refs:
        by_uid.setdefault(uid, []).append((stamp, q[ref_idx]))
    states = sorted(tr.states, key=lambda s: s[0])
    st_t = np.array([s[0] for s in states])
    groups: dict[str, dict[str, list]] = {"tempo_1.0": {}, f"tempo_>={fast:g}": {}}
    for uid, refs in by_uid.items():
        t = tempo.get(uid)
        if t is None:
            continue
        g = "tempo_1.0" if t <= 1.005 else (f"tempo_>={fast:g}" if t >= fast else None)
        if g is None or len(refs) < 2:
            continue
        rt = np.array([r[0] for r in refs])
        rq = np.stack([r[1] for r in refs])
        lo, hi = np.searchsorted(st_t, [rt[0], rt[-1]])
        if hi - lo < 2:
            continue
        q = np.stack([states[k][1][st_idx] for k in range(lo, hi)])
        qd = np.stack([states[k][2][st_idx] for k in range(lo, hi)])
        ref = np.stack([np.interp(st_t[lo:hi], rt, rq[:, j]) for j in range(len(names))], axis=1)
        d = groups[g]
        d.setdefault("abs_err", []).append(np.abs(q - ref))
        d.setdefault("speed", []).append(np.abs(qd).max(axis=0))
        d.setdefault("over", []).append(np.abs(qd) > vendor)  # (samples, joints)
        dt = np.maximum(np.diff(rt), 1e-6)[:, None]
        d.setdefault("ref_speed", []).append((np.abs(np.diff(rq, axis=0)) / dt).max(axis=0))
        d.setdefault("uids", []).append(uid)
    out: dict = {}
    parts = {
        "arms": np.array(["finger" not in n for n in names]),
        "hands": np.array(["finger" in n for n in names]),
    }
    for g, d in groups.items():
        if not d:
            out[g] = {"sentences": 0}
            continue
        peak = np.max(np.stack(d["speed"]), axis=0)  # measured, per joint [rad/s]
        ref_peak = np.max(np.stack(d["ref_speed"]), axis=0)  # commanded
        row: dict = {"sentences": len(d["uids"])}
        err = np.stack([e.reshape(-1, len(names)).mean(axis=0) for e in d["abs_err"]])
        for part, mask in parts.items():
            jv = int(np.argmax(np.where(mask, peak / vendor, -1)))
            jr = int(np.argmax(np.where(mask, ref_peak / command, -1)))
            row[part] = {
                "joint_mae_rad": round(float(err[:, mask].mean()), 4),
                "measured_peak_over_vendor_velocity": round(float(peak[jv] / vendor[jv]), 3),
                "measured_peak_joint": names[jv],
                "measured_samples_over_vendor_velocity": round(
                    float(np.concatenate(d["over"])[:, mask].any(axis=1).mean()), 5
                ),
                "reference_peak_over_command_velocity": round(float(ref_peak[jr] / command[jr]), 3),
                "reference_peak_joint": names[jr],
            }
        row["joint_mae_rad"] = round(float(err.mean()), 4)
        out[g] = row
    keys = list(groups)
    if out[keys[0]].get("joint_mae_rad") and out[keys[1]].get("joint_mae_rad"):
        out["mae_ratio_fast_over_1.0"] = round(
            out[keys[1]]["joint_mae_rad"] / out[keys[0]]["joint_mae_rad"], 4
        )
    return out


def pct(x: list[float]) -> dict:
    if not x:
        return {"p50": None, "p95": None, "max": None, "n": 0}
    return {
        "p50": round(float(np.percentile(x, 50)), 3),
        "p95": round(float(np.percentile(x, 95)), 3),
        "max": round(float(np.max(x)), 3),
        "n": len(x),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter
    )
    ap.add_argument("--via", choices=("text", "asr"), default="text", help="typed or spoken")
    ap.add_argument("--interval", type=float, default=2.5, help="[s] between sentence starts")
    ap.add_argument("--jitter", type=float, default=0.0, help="[s] uniform +- on the interval")
    ap.add_argument("--duration", type=float, default=180.0, help="[s] of sentences")
    ap.add_argument("--quick", action="store_true", help="30 s (a smoke run)")
    ap.add_argument("--fast", type=float, default=1.2, help="tempo of the 'fast' group")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--split", choices=("test", "val"), default="test",
        help="SynthSign split the sentences come from (val to tune, test to report)",
    )  # fmt: skip
    ap.add_argument("--settle", type=float, default=30.0, help="[s] to wait after the last")
    add_graph_arguments(ap)
    ap.add_argument("--dump", type=Path, help="save references, joint states, events (npz)")
    args = ap.parse_args(argv)
    duration = 30.0 if args.quick else args.duration
    rng = random.Random(args.seed)
    starts, t = [], 0.0
    while t < duration:
        starts.append(t)
        t += args.interval + rng.uniform(-args.jitter, args.jitter)
    texts = corpus_sentences(len(starts), args.seed, args.split)

    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from robostar_msgs.msg import AudioChunk, PipelineEvent
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    tmp = Path(tempfile.mkdtemp(prefix="bench_pace_"))
    pcm = speech_timeline(texts, starts, tmp) if args.via == "asr" else None
    graph = LaunchedGraph(["--input", "speech"] if args.via == "asr" else [], args.param)

    rclpy.init()
    node = Node("robostar_bench_pace")
    tr = Tracker()
    # VOLATILE: matches any publisher (a TRANSIENT_LOCAL subscription misses VOLATILE ones)
    node.create_subscription(String, T.TEXT, tr.on_text, QoSProfile(depth=50))
    node.create_subscription(PipelineEvent, T.EVENTS, tr.on_event, T.qos_profile(T.EVENTS))
    node.create_subscription(JointState, T.JOINT_REFERENCE, tr.on_reference,
                             T.qos_profile(T.JOINT_REFERENCE))  # fmt: skip
    node.create_subscription(JointState, T.JOINT_STATES, tr.on_state,
                             T.qos_profile(T.JOINT_STATES))  # fmt: skip
    text_pub = node.create_publisher(String, T.TEXT, QoSProfile(depth=50))
    audio_pub = node.create_publisher(AudioChunk, T.AUDIO, T.qos_profile(T.AUDIO))
    spinner = BackgroundSpin(node, 0.02)
    out: dict = {}
    t_run = time.monotonic()
    try:
        t_end = time.monotonic() + 240
        want = ["loaded generator", "matched a token publisher"]
        want += ["asr"] if args.via == "asr" else []
        while not all(w in graph.log for w in want):
            if time.monotonic() > t_end or not graph.alive():
                raise SystemExit("pace: the graph did not start:\n" + graph.log[-3000:])
            time.sleep(0.2)
        pub = audio_pub if args.via == "asr" else text_pub
        while pub.get_subscription_count() == 0 or node.count_publishers(T.JOINT_STATES) == 0:
            if time.monotonic() > t_end:
                raise SystemExit("pace: the graph's inputs / outputs never matched")
            time.sleep(0.05)
        time.sleep(2.0)
        t0 = time.monotonic()
        if args.via == "text":
            for s, text in zip(starts, texts, strict=True):
                while time.monotonic() < t0 + s:
                    time.sleep(0.005)
                text_pub.publish(String(data=text))
        else:
            n = 1600  # 0.1 s
            for i in range(0, len(pcm), n):
                while time.monotonic() < t0 + (i + n) / 16000:
                    time.sleep(0.002)
                audio_pub.publish(
                    AudioChunk(sample_rate=16000, channels=1, samples=pcm[i : i + n].tolist())
                )
        # let the graph finish (or drop) what it heard
        t_settle = time.monotonic() + args.settle
        while time.monotonic() < t_settle:
            with tr.lock:
                busy = [u for u in tr.queued if not settled(tr.events.get(u, []))]
                heard_all = len(tr.queued) + len(tr.generator_rejects) >= len(tr.texts)
            if not busy and heard_all and (args.via == "text" or tr.texts):
                break
            time.sleep(0.5)
        time.sleep(1.0)
        with tr.lock:
            signed, dropped, failed, lag, tempo = [], Counter(), Counter(), [], {}
            unaccounted = []
            for uid in tr.queued:
                ev = tr.events.get(uid, [])
                fin = any(s == "retarget" and st == EventState.FINISHED for s, st, _ in ev)
                bad = [(s, st, d) for s, st, d in ev if st in (EventState.FAILED,
                                                               EventState.DROPPED)]  # fmt: skip
                if bad:
                    s, st, d = bad[0]
                    what = dropped if st == EventState.DROPPED else failed
                    what[f"{s}: " + re.sub(r"\d+(\.\d+)?", "N", d)[:90]] += 1
                elif fin:
                    signed.append(uid)
                    tempo[uid] = tempo_of(ev) or 1.0
                else:
                    unaccounted.append(uid)
            heard = {}
            for t_text, text in tr.texts:  # the first /robostar/text of each sentence
                heard.setdefault(text, t_text)
            for uid in signed:
                text = tr.queued[uid][0]
                if uid in tr.first_ref and text in heard:
                    lag.append(tr.first_ref[uid] - heard[text])
            tempi = sorted(tempo.values())
            out = {
                "via": args.via,
                "split": args.split,
                "interval_s": args.interval,
                "jitter_s": args.jitter,
                "duration_s": duration,
                "params": args.param,
                "sentences": {
                    "published": len(starts),
                    "heard": len(tr.texts),
                    "accepted": len(tr.queued),
                    "signed": len(signed),
                    "dropped": dict(dropped),
                    "failed": dict(failed),
                    "rejected_by_generator": dict(Counter(tr.generator_rejects)),
                    "unaccounted": len(unaccounted),
                },
                "lag_s": pct(lag),
                "tempo": {
                    "max": max(tempi) if tempi else None,
                    "histogram": dict(Counter(f"{t:.1f}" for t in tempi)),
                },
                "tracking": tracking_and_speed(tr, tempo, args.fast),
            }
        out["crashes"], out["respawns"] = graph.crashes(), graph.respawns()
        out["seconds"] = round(time.monotonic() - t_run, 1)
    finally:
        spinner.stop()
        node.destroy_node()
        rclpy.try_shutdown()
        graph.stop()
    print(json.dumps(out, indent=1))
    if args.dump:
        with tr.lock:
            np.savez_compressed(
                args.dump,
                ref_t=np.array([r[0] for r in tr.refs]),
                ref_uid=np.array([r[1] for r in tr.refs]),
                ref_q=np.array([r[2] for r in tr.refs]),
                ref_names=np.array(tr.ref_names),
                st_t=np.array([s[0] for s in tr.states]),
                st_q=np.array([s[1] for s in tr.states]),
                st_qd=np.array([s[2] for s in tr.states]),
                st_names=np.array(tr.state_names),
                events=json.dumps(tr.events),
            )
    write_outputs(out, graph.log, args.json, args.log)
    ok = out.get("crashes") == 0 and out.get("sentences", {}).get("unaccounted") == 0
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

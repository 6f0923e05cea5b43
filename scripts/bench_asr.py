#!/usr/bin/env python3
"""ASR benchmark: WER, exact-sentence rate and real-time factor on espeak-ng speech.

Sentences: held-out SynthSign TEST sentences (the adapted LM is built from SynthSign TRAIN),
or text files given with --train/--test. Each test sentence is spoken by espeak-ng (16 kHz
mono via sox) and transcribed by pocketsphinx with the wheel's generic LM, with the adapted
LM, and with both and the per-utterance choice between them (``auto``, the default; whole
utterance and streamed in 0.1 s chunks). The acoustic model is the one adapted to espeak-ng's
voice (``--hmm espeak``, adapted on SynthSign TRAIN sentences only) unless ``--hmm en-us``.
Prints one JSON object.

    .venv/bin/python scripts/bench_asr.py --n 50 [--train FILE --test FILE] [--latency]

--latency also streams several utterances through the ASR node logic (``StreamTranscriber``)
in real time and reports end-of-speech -> text latency; --node-latency does the same through
the real node (subprocess, /robostar/audio -> /robostar/text over DDS, localhost-only and a
private ROS_DOMAIN_ID); --long-stream runs the endpointer over an hour of synthetic audio
and reports its peak memory.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import jiwer
import numpy as np
from tqdm import tqdm

from robostar_asr.adapted import AdaptedModelConfig, build_adapted_model
from robostar_asr.audio import load_audio
from robostar_asr.choice import ChoiceModel, ChoosingRecognizer
from robostar_asr.eval_sets import open_domain_set
from robostar_asr.pocketsphinx_backend import PocketsphinxRecognizer
from robostar_asr.text import normalize
from robostar_asr.tts import espeak_wav
from robostar_data.synth.lm_text import DEFAULT_AUGMENT_SEEDS, lm_sentences

# Everyday sentences outside the SynthSign grammar, for the open-speech rows.
OPEN_SENTENCES = [
    "i would like to visit my grandmother",
    "we played football in the park",
    "the meeting was cancelled because of the snow",
    "please turn off the lights in the kitchen",
    "she is reading a newspaper on the train",
    "turn left at the next corner",
    "my computer is not working",
    "the weather is beautiful today",
    "can you tell me where the hospital is",
    "i forgot my umbrella at the office",
]


def _read_lines(path: Path) -> list[str]:
    return [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip()]


def evaluate(name: str, rec, clips: list, refs: list[str], *,
             stream: bool) -> dict:  # fmt: skip
    hyps, sources, decode_s, audio_s = [], [], 0.0, 0.0
    for audio in tqdm(clips, desc=name, leave=False):
        if stream:
            rec.start()
            for i in range(0, audio.size, 1600):
                rec.feed(audio[i : i + 1600])
            t = rec.finish()
        else:
            t = rec.transcribe(audio)
        hyps.append(t.text)
        sources.append(t.source)
        decode_s += t.timing.decode_s
        audio_s += t.timing.audio_s
    wer = jiwer.wer([normalize(r) for r in refs], [h if h else "<empty>" for h in hyps])
    exact = float(np.mean([normalize(r) == h for r, h in zip(refs, hyps, strict=True)]))
    row = {"wer": round(wer, 4), "exact_sentence_rate": round(exact, 4),
           "rtf": round(decode_s / audio_s, 4)}  # fmt: skip
    if isinstance(rec, ChoosingRecognizer):
        row["chose_generic"] = sum(s == "generic" for s in sources)
    return row | {"examples": [
        {"ref": normalize(r), "hyp": h} for r, h in list(zip(refs, hyps, strict=True))[:3]
    ]}  # fmt: skip


def node_latency(model, clips: list, *, chunk_s: float = 0.1, domain: Path | None = None,
                 hmm: str = "", choice_model: str = "") -> dict:  # fmt: skip
    """... with ``domain``: the node's default lm=auto on that domain text, else the adapted LM."""
    import os
    import random
    import re
    import subprocess

    import rclpy
    from rclpy.node import Node
    from robostar_msgs.msg import AudioChunk, PipelineEvent
    from std_msgs.msg import String

    from robostar_asr.audio import float_to_int16
    from robostar_core import topics as T

    os.environ["ROS_DOMAIN_ID"] = str(random.Random().randint(100, 199))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    rng = np.random.default_rng(0)
    gap = (1e-3 * rng.standard_normal(round(1.5 * 16000))).astype(np.float32)
    pcm = float_to_int16(np.concatenate([gap, *[np.concatenate([c, gap]) for c in clips]]))
    lm = (["-p", "lm:=auto", "-p", f"domain:={domain}"] if domain else
          ["-p", f"lm:={model.lm_path}", "-p", f"dict:={model.dict_path}"])  # fmt: skip
    lm += ["-p", f"hmm:={hmm}"] if hmm else []
    lm += ["-p", f"choice_model:={choice_model}"] if choice_model else []
    proc = subprocess.Popen(
        [sys.executable, "-m", "robostar_asr.node", "--ros-args", "-p", "source:=topic", *lm],
        env=dict(os.environ), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    rclpy.init()
    node = Node("asr_latency_bench")
    texts: list[tuple[float, str]] = []
    events: list[str] = []
    node.create_subscription(String, T.TEXT, lambda m: texts.append((time.perf_counter(), m.data)),
                             T.qos_profile(T.TEXT))  # fmt: skip
    node.create_subscription(PipelineEvent, T.EVENTS,
                             lambda e: events.append(e.detail) if e.state == e.FINISHED else None,
                             T.qos_profile(T.EVENTS))  # fmt: skip
    pub = node.create_publisher(AudioChunk, T.AUDIO, T.qos_profile(T.AUDIO))
    try:
        deadline = time.monotonic() + 60
        while pub.get_subscription_count() == 0 or node.count_publishers(T.TEXT) == 0:
            if time.monotonic() > deadline:
                raise RuntimeError("ASR node did not start")
            rclpy.spin_once(node, timeout_sec=0.1)
        t_settle = time.monotonic() + 2.0
        while time.monotonic() < t_settle:
            rclpy.spin_once(node, timeout_sec=0.1)
        n = round(chunk_s * 16000)
        sent: list[float] = []
        t0 = time.perf_counter()
        for k, i in enumerate(range(0, pcm.size, n)):
            while time.perf_counter() < t0 + (i + n) / 16000:
                rclpy.spin_once(node, timeout_sec=0.005)
            sent.append(time.perf_counter())
            pub.publish(AudioChunk(sample_rate=16000, channels=1, samples=pcm[i : i + n].tolist()))
            del k
        t_end = time.monotonic() + 5
        while time.monotonic() < t_end and len(texts) < len(clips):
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        proc.terminate()
        proc.wait(timeout=10)
    rows = []
    for (t_text, text), detail in zip(texts, events, strict=False):
        m = re.search(r"speech_end_s=([0-9.]+)", detail)
        end_chunk = min(int(float(m.group(1)) * 16000 - 1) // n, len(sent) - 1) if m else None
        lat = round(t_text - sent[end_chunk], 4) if end_chunk is not None else None
        rows.append({"text": text, "speech_end_to_text_s": lat})
    lat = [r["speech_end_to_text_s"] for r in rows if r["speech_end_to_text_s"] is not None]
    return {
        "n_clips": len(clips), "n_messages": len(texts), "chunk_s": chunk_s,
        "speech_end_to_text_s_mean": round(float(np.mean(lat)), 4) if lat else None,
        "speech_end_to_text_s_max": round(float(np.max(lat)), 4) if lat else None,
        "utterances": rows,
    }  # fmt: skip


def long_stream_memory(hours: float = 1.0) -> dict:
    """Endpointer over ``hours`` of alternating tone bursts and noise; peak traced memory."""
    import tracemalloc

    from robostar_asr.endpoint import Endpointer, EndpointerConfig, SpeechEnded

    t = np.arange(16000 * 8) / 16000
    burst = 0.1 * np.sin(2 * np.pi * 200 * t) * (0.6 + 0.4 * np.sin(2 * np.pi * 4 * t))
    block = np.concatenate([burst, 1e-3 * np.random.default_rng(0).standard_normal(16000 * 4)])
    block = block.astype(np.float32)
    ep = Endpointer(EndpointerConfig(keep_audio=False))
    n_blocks = int(hours * 3600 / 12)
    tracemalloc.start()
    t0 = time.perf_counter()
    n_utt, peak_buf = 0, 0
    for _ in tqdm(range(n_blocks), desc="long stream", leave=False):
        for i in range(0, block.size, 1600):
            n_utt += sum(isinstance(e, SpeechEnded) for e in ep.process(block[i : i + 1600]))
            peak_buf = max(peak_buf, ep.buffered_samples())
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "hours": hours,
        "utterances": n_utt,
        "wall_s": round(time.perf_counter() - t0, 1),
        "peak_traced_mb": round(peak / 2**20, 2),
        "peak_buffered_samples": peak_buf,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--n", type=int, default=50, help="number of test sentences (default 50)")
    p.add_argument("--train", type=Path, help="training sentences file (default SynthSign train)")
    p.add_argument("--test", type=Path, help="test sentences file (default SynthSign test)")
    p.add_argument("--seed", type=int, default=0, help="SynthSign seed")
    p.add_argument(
        "--no-augment",
        action="store_true",
        help="LM from SynthSign train only (no sentences of other seeds)",
    )
    p.add_argument("--wpm", type=int, default=130, help="espeak-ng speaking rate [words/min]")
    p.add_argument("--voice", default="en-us", help="espeak-ng voice")
    p.add_argument("--open-weight", type=float, default=AdaptedModelConfig.open_weight)
    p.add_argument("--open-vocab", type=int, default=AdaptedModelConfig.open_vocab_size)
    p.add_argument(
        "--open",
        action="store_true",
        help="also rows on everyday open-domain sentences (generic/adapted/auto)",
    )
    p.add_argument(
        "--open-domain",
        action="store_true",
        help="also rows on the project's 52-sentence open-domain set (src/robostar_asr/"
        "eval_sets/open_domain.txt), validation and held-out halves",
    )
    p.add_argument(
        "--generic-lm",
        type=Path,
        default=None,
        help="a generic ARPA LM: adds the 'mixed' recogniser (domain LM interpolated with it)",
    )
    p.add_argument("--lm-weight", type=float, default=0.5, help="domain weight of 'mixed'")
    p.add_argument("--no-stream", action="store_true", help="skip the streamed-decoding rows")
    p.add_argument("--latency", action="store_true", help="also measure stream latency")
    p.add_argument("--node-latency", action="store_true", help="latency through the ROS node")
    p.add_argument("--long-stream", action="store_true", help="hour-long endpointer memory")
    p.add_argument("--workdir", type=Path, help="keep WAVs and the LM here (default: temp)")
    p.add_argument(
        "--hmm",
        default="espeak",
        help="acoustic model directory for every recogniser: 'espeak' (default: the one "
        "adapted to espeak-ng's voice, the voice of this benchmark and of the demo; robostar "
        "adapt-asr --espeak), 'en-us' (the wheel's model), or a directory",
    )
    p.add_argument("--choice-model", default="", help="the chooser's JSON ('' = shipped)")
    args = p.parse_args(argv)

    extra: list[str] = []
    if args.train:
        train = _read_lines(args.train)
    else:
        seeds = () if args.no_augment else DEFAULT_AUGMENT_SEEDS
        train, extra = lm_sentences("train", seed=args.seed, augment_seeds=seeds)
    test = _read_lines(args.test) if args.test else lm_sentences("test", seed=args.seed)[0]
    train_set = {normalize(s) for s in train}
    held_out = [s for s in dict.fromkeys(test) if normalize(s) not in train_set]
    test = held_out[: args.n]
    if not test:
        print("no held-out test sentences", file=sys.stderr)
        return 1

    from robostar.adapt_asr import resolve_acoustic_model

    hmm = resolve_acoustic_model(args.hmm)
    am = {"hmm_path": hmm} if hmm else {}
    choice = ChoiceModel.resolve(args.choice_model, hmm)
    with tempfile.TemporaryDirectory() as tmp:
        work = args.workdir or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        cfg = AdaptedModelConfig(open_weight=args.open_weight, open_vocab_size=args.open_vocab)
        t0 = time.perf_counter()
        model = build_adapted_model(train, work / "lm", extra_words=extra, config=cfg)
        build_s = time.perf_counter() - t0
        clips = []
        for i, s in enumerate(tqdm(test, desc="espeak-ng", leave=False)):
            wav = espeak_wav(
                s, work / f"test_{i:03d}.wav", voice=args.voice, words_per_minute=args.wpm
            )
            clips.append(load_audio(wav))
        generic = PocketsphinxRecognizer.generic(**am)
        adapted = PocketsphinxRecognizer.adapted(model, **am)
        rows = {
            "generic": evaluate("generic", generic, clips, test, stream=False),
            "adapted": evaluate("adapted", adapted, clips, test, stream=False),
        }
        if not args.no_stream:
            rows["generic_streamed"] = evaluate("generic-s", generic, clips, test, stream=True)
            rows["adapted_streamed"] = evaluate("adapted-s", adapted, clips, test, stream=True)
        # the default recogniser: both LMs, the better transcript chosen per utterance
        auto = ChoosingRecognizer(
            PocketsphinxRecognizer.adapted(model, **am),
            PocketsphinxRecognizer.generic(**am),
            choice,
        )
        rows["auto"] = evaluate("auto", auto, clips, test, stream=False)
        if not args.no_stream:
            rows["auto_streamed"] = evaluate("auto-s", auto, clips, test, stream=True)
        if args.open:
            oclips = [load_audio(espeak_wav(s, work / f"open_{i:02d}.wav", voice=args.voice,
                                            words_per_minute=args.wpm))
                      for i, s in enumerate(OPEN_SENTENCES)]  # fmt: skip
            for name, rec in (("generic", generic), ("adapted", adapted), ("auto", auto)):
                rows[f"open_{name}"] = evaluate(f"o-{name}", rec, oclips, OPEN_SENTENCES,
                                                stream=False)  # fmt: skip
        mixed = None
        if args.generic_lm is not None:
            from robostar_asr.adapted import mixed_adapted_model
            from robostar_asr.domain import DomainText

            mixed_model = mixed_adapted_model(
                DomainText(tuple(train), tuple(extra)), args.generic_lm, weight=args.lm_weight,
                config=cfg, root=work / "cache",
            )  # fmt: skip
            mixed = PocketsphinxRecognizer.adapted(mixed_model, **am)
            rows["mixed"] = evaluate("mixed", mixed, clips, test, stream=False)
        if args.open_domain:
            for half, sents in open_domain_set().items():
                oclips = [load_audio(espeak_wav(s, work / f"od_{half}_{i:02d}.wav",
                                                voice=args.voice, words_per_minute=args.wpm))
                          for i, s in enumerate(sents)]  # fmt: skip
                # fresh decoders for every set: pocketsphinx's running cepstral mean carries
                # over between utterances, so what was decoded before would change the result
                recs = {
                    "generic": PocketsphinxRecognizer.generic(**am),
                    "adapted": PocketsphinxRecognizer.adapted(model, **am),
                    "auto": ChoosingRecognizer(
                        PocketsphinxRecognizer.adapted(model, **am),
                        PocketsphinxRecognizer.generic(**am),
                        choice,
                    ),
                }
                if mixed is not None:
                    recs["mixed"] = PocketsphinxRecognizer.adapted(mixed_model, **am)
                for name, rec in recs.items():
                    rows[f"open_domain_{half}_{name}"] = evaluate(
                        f"od-{half}-{name}", rec, oclips, sents, stream=False
                    )
        out = {
            "espeak": {"voice": args.voice, "words_per_minute": args.wpm},
            "acoustic_model": hmm or "en-us (wheel)",
            "lm_text": "train"
            if args.train or args.no_augment
            else f"train+seeds{DEFAULT_AUGMENT_SEEDS[0]}-{DEFAULT_AUGMENT_SEEDS[-1]}",
            "n_test": len(test),
            "n_train": len(train),
            "audio_s": round(float(sum(c.size for c in clips)) / 16000, 2),
            "lm_build_s": round(build_s, 2),
            "lm_bytes": model.lm_path.stat().st_size,
            "dict_bytes": model.dict_path.stat().st_size,
            "espeak_pronunciations": model.n_generated,
            "results": rows,
            "wer_ratio_adapted_over_generic": round(
                rows["adapted"]["wer"] / max(rows["generic"]["wer"], 1e-9), 4
            ),
        }
        if not args.no_stream:
            out["wer_ratio_streamed"] = round(
                rows["adapted_streamed"]["wer"] / max(rows["generic_streamed"]["wer"], 1e-9), 4
            )
        if args.latency:
            from robostar_asr.stream import measure_latency

            out["latency_adapted"] = measure_latency(adapted, clips[:5], work=work)
            out["latency_auto"] = measure_latency(auto, clips[:5], work=work)
        if args.node_latency:
            out["node_latency_adapted"] = node_latency(model, clips[:5], hmm=hmm)
            from robostar_asr.domain import DomainText

            domain = DomainText(tuple(train), tuple(extra)).save(work / "domain.json")
            out["node_latency_auto"] = node_latency(
                model, clips[:5], domain=domain, hmm=hmm, choice_model=args.choice_model
            )
        if args.long_stream:
            out["long_stream"] = long_stream_memory(1.0)
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Start the RoBoSTAR node graph as separate processes (plain Python, no ros2 launch).

Examples::

    robostar launch                          # text in, MuJoCo sim out
    robostar launch --input speech           # + ASR node on /robostar/audio
    robostar launch --controller hardware    # real G1 bridge (dry-run!)
    robostar launch --controller hardware --fake-robot   # loopback fake G1
    robostar launch --record outputs/bags/run1
    robostar launch -p generator.checkpoint=/path/to/gen.pt -p sim.kp_scale=0.8

Then, in another shell: ``robostar say --wait "Nice to meet you."``.

By default the graph gets a private ROS_DOMAIN_ID (printed; export the same value in the
shell you run say.py from) and localhost-only discovery. Pass --domain-id and --discovery
to join a real network (e.g. the robot's). Every node's lines are prefixed with its name;
a crashed node is respawned (--no-respawn to disable); Ctrl-C or SIGTERM stops every child
within a few seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import sys
from pathlib import Path
from typing import Any

from robostar.supervisor import ProcessSpec, Supervisor

# node key -> python module (run with `python -m`) and default parameters
NODES: dict[str, dict[str, Any]] = {
    "asr": {"module": "robostar_asr.node", "params": {}},
    "generator": {"module": "robostar_generator.node", "params": {}},
    "retarget": {"module": "robostar_retarget.node", "params": {}},
    "sim": {"module": "robostar_sim.node", "params": {}},
    "hardware": {"module": "robostar_sim.bridge_node", "params": {}},
}


def _ros_value(v: str) -> str:
    return v  # passed through as `-p name:=value`; rclpy parses YAML scalars


def build_specs(args: argparse.Namespace, config: dict[str, Any]) -> list[ProcessSpec]:
    """The processes for the selected input and controller."""
    py = sys.executable
    wanted = ["generator", "retarget", "hardware" if args.controller == "hardware" else "sim"]
    if args.input == "speech":
        wanted.insert(0, "asr")
    overrides: dict[str, dict[str, str]] = {}
    for item in args.param:
        key, _, value = item.partition("=")
        key = key.removesuffix(":")  # NODE.PARAM:=VALUE (the ROS spelling) = NODE.PARAM=VALUE
        node, _, pname = key.partition(".")
        if not pname or node not in NODES:
            raise SystemExit(
                f"launch: bad -p {item!r}; use NODE.PARAM=VALUE, NODE in {list(NODES)}"
            )
        overrides.setdefault(node, {})[pname] = value
    specs = []
    for key in wanted:
        node_cfg = {**NODES[key], **config.get("nodes", {}).get(key, {})}
        params = {**node_cfg.get("params", {}), **overrides.get(key, {})}
        if key == "asr" and params.get("lm", "auto") in ("auto", "adapted", "mixed"):
            # the speech stage knows no corpus: hand it SynthSign's domain text (cached file)
            from robostar.domain import synthsign_domain_file

            params.setdefault("domain", str(synthsign_domain_file()))
        if key == "hardware":  # the robot side of the bridge (Cyclone DDS, unitree_hg types)
            params.setdefault("dds_domain", args.robot_domain)
            if args.fake_robot:
                params.setdefault("network_interface", "lo")
        argv = [py, "-m", node_cfg["module"]]
        if params:
            argv += ["--ros-args"]
            for k, v in params.items():
                argv += ["-p", f"{k}:={_ros_value(str(v))}"]
        specs.append(ProcessSpec(key, argv, respawn=args.respawn, max_respawns=args.max_respawns))
    if args.controller == "hardware" and args.fake_robot:
        fake = [
            py,
            "-m",
            "robostar_sim.fake_g1",
            "--domain",
            str(args.robot_domain),
            "--interface",
            "lo",
        ]
        specs.insert(0, ProcessSpec("fake_g1", fake, respawn=args.respawn))
    if args.record:
        rec = [
            py,
            "-m",
            "robostar.record",
            "--out",
            str(args.record),
            "--storage",
            args.storage,
        ]
        specs.insert(0, ProcessSpec("recorder", rec, respawn=False))
    return specs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n\n", 1)[1],
    )
    ap.add_argument("--input", choices=("text", "speech"), default="text")
    ap.add_argument("--controller", choices=("sim", "hardware"), default="sim")
    ap.add_argument(
        "--fake-robot",
        action="store_true",
        help="with --controller hardware: also start the loopback fake G1",
    )
    ap.add_argument(
        "--robot-domain",
        type=int,
        default=None,
        help="DDS domain of the robot's low-level topics (default: 0, the G1's; "
        "with --fake-robot a private one next to ROS_DOMAIN_ID)",
    )
    ap.add_argument("--record", type=Path, default=None, help="record every topic to this bag")
    ap.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    ap.add_argument(
        "--config",
        type=Path,
        default=None,
        help='JSON file: {"nodes": {"generator": {"params": {...}}, ...}}',
    )
    ap.add_argument(
        "-p",
        "--param",
        action="append",
        default=[],
        metavar="NODE.PARAM=VALUE",
        help="override a node parameter (repeatable)",
    )
    ap.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID or a random private one)",
    )
    ap.add_argument(
        "--discovery",
        choices=("LOCALHOST", "SUBNET"),
        default="LOCALHOST",
        help="ROS_AUTOMATIC_DISCOVERY_RANGE",
    )
    ap.add_argument("--respawn", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument("--max-respawns", type=int, default=5)
    ap.add_argument("--grace", type=float, default=3.0, help="[s] SIGINT->SIGTERM on stop")
    args = ap.parse_args(argv)

    config = json.loads(args.config.read_text()) if args.config else {}
    env = dict(os.environ)
    if args.domain_id is not None:
        domain = args.domain_id
    elif "ROS_DOMAIN_ID" in env:
        domain = int(env["ROS_DOMAIN_ID"])
    else:
        domain = random.randint(100, 199)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = args.discovery
    if args.robot_domain is None:
        args.robot_domain = (domain + 1) % 233 if args.fake_robot else 0
    specs = build_specs(args, config)
    print(
        f"[launch] ROS_DOMAIN_ID={domain} discovery={args.discovery} "
        f"nodes={[s.name for s in specs]}",
        flush=True,
    )
    sup = Supervisor(specs, env=env)

    def on_signal(signum: int, _frame: object) -> None:
        print(f"[launch] {signal.Signals(signum).name}: stopping", flush=True)
        codes = sup.stop(grace=args.grace)
        print(f"[launch] stopped: {codes}", flush=True)
        os._exit(0)

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    sup.start()
    sup.wait()
    print("[launch] every node has exited", flush=True)
    return 1


if __name__ == "__main__":
    sys.exit(main())

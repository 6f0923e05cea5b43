"""robostar_sim stays free of torch (it runs on the robot's computer)."""

from __future__ import annotations

import subprocess
import sys

MODULES = [
    "robostar_sim",
    "robostar_sim.bridge",
    "robostar_sim.bridge_loop",
    "robostar_sim.fake_robot",
    "robostar_sim.render",
    "robostar_sim.node",
    "robostar_sim.bridge_node",
]


def test_no_module_imports_torch() -> None:
    code = "import sys\n" + "".join(f"import {m}\n" for m in MODULES)
    code += "assert 'torch' not in sys.modules, 'torch imported'\n"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_the_bridge_node_starts_without_the_generator_the_retargeter_or_mink(ros_env) -> None:
    """The robot computer runs the bridge: building the node (parameters, model, DDS to the
    robot) loads none of the generator, the retargeter, mink or torch."""
    code = """
import random, sys
import rclpy
from robostar_sim.bridge_node import BridgeNode
dds = str(random.randint(150, 230))
rclpy.init(args=["--ros-args", "-p", "dds_domain:=" + dds, "-p", "network_interface:=lo"])
node = BridgeNode()
heavy = ("robostar_generator", "robostar_retarget", "mink", "torch", "qpsolvers")
print("LOADED", sorted({m.split(".")[0] for m in sys.modules} & set(heavy)))
node.destroy_node()
rclpy.try_shutdown()
"""
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=ros_env
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "LOADED []" in proc.stdout, proc.stdout[-2000:]

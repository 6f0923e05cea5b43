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

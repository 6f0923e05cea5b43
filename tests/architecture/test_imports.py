"""The package graph holds (tests/architecture/imports.py), and the scan catches each rule."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.architecture.imports import check_tree

SRC = Path(__file__).resolve().parents[2] / "src"


def test_the_source_tree_keeps_the_package_graph() -> None:
    violations = check_tree(SRC)
    assert not violations, "\n".join(map(str, violations))


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return tmp_path


@pytest.mark.parametrize(
    ("rel", "text", "rule"),
    [
        ("robostar_sim/sim.py", "from robostar_retarget.robot import X\n", "may not import"),
        ("robostar_sim/model.py", "def f():\n    import robostar_generator\n", "may not import"),
        ("robostar_core/bag.py", "from robostar_sim import sim\n", "may not import"),
        ("robostar_core/motion/fk.py", "def f():\n    import torch\n", "never imports torch"),
        ("robostar_asr/lm.py", "from robostar_data import synth\n", "may not import"),
        ("robostar_generator/cli.py", "from robostar import cli\n", "may not import"),
        ("robostar_retarget/x.py", "from robostar_generator.model import Y\n", "may not import"),
        ("robostar_retarget/service.py", "import rclpy\n", "rclpy at module level"),
        ("robostar_core/topics.py", "try:\n    import rclpy\nexcept OSError:\n    x = 1\n", "rcl"),
        # the product never imports research code; research packages stack one way
        ("robostar_generator/spelling.py", "from robostar_baselines.lexicon import W\n", "may"),
        ("robostar_generator/model/r.py", "def f():\n    import robostar_data\n", "may not"),
        ("robostar_retarget/stream.py", "from robostar_eval import dtw\n", "may not import"),
        ("robostar_sim/sim.py", "from robostar_training import log\n", "may not import"),
        ("robostar_data/synth/corpus.py", "from robostar_generator import model\n", "may not"),
        ("robostar_eval/suite.py", "from robostar_training.log import CurveLog\n", "may not"),
        ("robostar_training/trainer.py", "from robostar_baselines import study\n", "may not"),
    ],
)
def test_each_forbidden_import_is_reported(tmp_path: Path, rel: str, text: str, rule: str) -> None:
    found = check_tree(_tree(tmp_path, {rel: text}))
    assert len(found) == 1 and rule in found[0].rule, found


def test_allowed_imports_pass(tmp_path: Path) -> None:
    files = {
        "robostar_retarget/node.py": "import rclpy\nfrom robostar_generator.tokenizer import T\n",
        "robostar_retarget/a.py": "from robostar_generator import assets\nimport robostar_core\n",
        "robostar_sim/bridge_node.py": "import rclpy\nfrom robostar_msgs.msg import P\n",
        "robostar_core/rosmain.py": "def run():\n    import rclpy\n",
        "robostar/cli.py": "import rclpy\nfrom robostar_sim import sim\nimport torch\n",
        "robostar_generator/model.py": "import torch\nfrom robostar_core.motion import layout\n",
        "robostar_eval/suite.py": "from robostar_generator import service\nimport robostar_data\n",
        "robostar_training/a.py": "from robostar_eval import dtw\nfrom robostar_data import x\n",
        "robostar_baselines/s.py": "from robostar_training import log\nimport robostar_eval\n",
        "robostar/evaluate.py": "from robostar_baselines import study\n",
    }
    assert check_tree(_tree(tmp_path, files)) == []

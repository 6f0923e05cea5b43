"""Node logs carry no third-party progress bars."""

from __future__ import annotations

import subprocess
import sys

_PROBE = """
import io, contextlib
import transformers  # imported before the node starts, as the generator node does
from transformers.utils import logging
from robostar_core.rosmain import quiet_third_party_progress
quiet_third_party_progress()
err = io.StringIO()
with contextlib.redirect_stderr(err):
    for _ in logging.tqdm(range(3), desc="Loading weights"):
        pass
print(logging.is_progress_bar_enabled(), repr(err.getvalue()))
"""


def test_transformers_progress_bars_are_off_in_nodes() -> None:
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "''"]

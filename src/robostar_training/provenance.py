"""How a trained artefact was made: the command line and the code version, for its manifest.

Trained checkpoints (tokenizer, generator, back-translator) store :func:`run_record` beside
their data fingerprint, so a model card can quote the exact command and anyone can rerun it.
"""

from __future__ import annotations

import shlex
import subprocess
import sys
from pathlib import Path

__all__ = ["run_record"]


def _git_commit(cwd: Path) -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    dirty = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=no"],
        cwd=cwd, capture_output=True, text=True, timeout=5,
    ).stdout.strip()  # fmt: skip
    return out.stdout.strip() + ("+dirty" if dirty else "")


def run_record(argv: list[str] | None = None) -> dict[str, str | None]:
    """``{"command": <the shell-quoted command line>, "git_commit": <HEAD[+dirty]> or None}``.

    The program is named relative to the working directory when it lies inside it
    (``scripts/train_generator.py``, not a machine's absolute path).
    """
    argv = list(sys.argv if argv is None else argv)
    prog = Path(argv[0]) if argv else Path("python")
    try:
        prog = prog.resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        prog = Path(prog.name)
    root = Path(__file__).resolve().parents[2]
    return {"command": shlex.join([str(prog), *argv[1:]]), "git_commit": _git_commit(root)}

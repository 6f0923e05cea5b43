"""The product runs from a wheel: no code under src/ reads a file under scripts/."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"


def _docstrings(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                ids.add(id(body[0].value))
    return ids


def scripts_paths(src: Path) -> list[str]:
    """``file:line`` of every string literal (not a docstring, not inside an f-string's text)
    that names the scripts folder as a path: ``"scripts"`` or ``"scripts/<file>"``."""
    found = []
    for path in sorted(src.rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        docs = _docstrings(tree)
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Constant)
                and isinstance(node.value, str)
                and id(node) not in docs
            ):
                v = node.value.strip()
                if v == "scripts" or (v.startswith("scripts/") and " " not in v):
                    found.append(f"{path.relative_to(src)}:{node.lineno}: {v!r}")
    return found


def test_nothing_in_src_reads_a_path_under_scripts() -> None:
    assert scripts_paths(SRC) == []


def test_the_check_finds_such_a_path(tmp_path: Path) -> None:
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "m.py").write_text(
        '"""Mentions scripts/launch.py in prose."""\n'
        "from pathlib import Path\n"
        'A = Path(__file__).parents[2] / "scripts" / "launch.py"\n'
        'B = "scripts/say.py"\n'
    )
    assert sorted(scripts_paths(tmp_path)) == [
        "pkg/m.py:3: 'scripts'",
        "pkg/m.py:4: 'scripts/say.py'",
    ]

"""The package graph as rules, and an AST scan that reports every import breaking them.

Allowed arrows (docs/architecture.md draws them):

- ``robostar_core`` imports no other package and never torch;
- ``robostar_asr``, ``robostar_generator`` (what the product runs: node, service, token
  stream, spelling plan, sign check, assets, the model and the tokenizer) and ``robostar_sim``
  import only the core; so does ``robostar_data`` (motion datasets, the sign dictionary,
  SynthSign);
- ``robostar_retarget`` imports the core and, from the generator, only what decoding tokens
  needs (the tokenizer and the embedded-asset lookup);
- the research packages stack: ``robostar_eval`` (metrics, back-translator, word recall) on
  the generator and the data, ``robostar_training`` (every training loop, schedules,
  checkpoints, distributed, provenance) on those and the evaluation, ``robostar_baselines``
  (baselines and the ablation study) on all of them; none of them is imported by a stage;
- the app ``robostar`` may import everything;
- ``robostar_msgs`` (the ROS interface package) may be imported by anyone.

``rclpy`` at module level is allowed only in node modules (``node.py``, ``*_node.py``) and in
the app; everywhere else it is imported inside the function that needs it, so the libraries
load without ROS.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

STAGES = ("robostar_asr", "robostar_generator", "robostar_retarget", "robostar_sim")
CORE = "robostar_core"
APP = "robostar"
DATA, EVAL, TRAINING, BASELINES = (
    "robostar_data",
    "robostar_eval",
    "robostar_training",
    "robostar_baselines",
)
RESEARCH = (DATA, EVAL, TRAINING, BASELINES)
ALLOWED: dict[str, tuple[str, ...]] = {
    CORE: (),
    "robostar_asr": (CORE,),
    "robostar_generator": (CORE,),
    "robostar_sim": (CORE,),
    "robostar_retarget": (
        CORE,
        "robostar_generator.tokenizer",
        "robostar_generator.assets",
    ),
    DATA: (CORE,),
    EVAL: (CORE, "robostar_generator", DATA),
    TRAINING: (CORE, "robostar_generator", DATA, EVAL),
    BASELINES: (CORE, "robostar_generator", DATA, EVAL, TRAINING),
    APP: (CORE, *STAGES, *RESEARCH),
}
ANYONE = ("robostar_msgs",)


@dataclass(frozen=True)
class Violation:
    module: str  # the importing module, dotted
    line: int
    imported: str
    rule: str

    def __str__(self) -> str:
        return f"{self.module}:{self.line} imports {self.imported}: {self.rule}"


def _within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def _imports(tree: ast.Module) -> list[tuple[str, int, bool]]:
    """(imported module, line, at module level) for every absolute import in ``tree``."""
    out: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, top: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno, top) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and child.level == 0 and child.module:
                mod = child.module
                # ``from pkg import sub`` may import the submodule pkg.sub
                out.extend((f"{mod}.{a.name}", child.lineno, top) for a in child.names)
            inner = top and not isinstance(
                child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef | ast.Lambda
            )
            visit(child, inner)

    visit(tree, True)
    return out


def check_tree(src: Path) -> list[Violation]:
    """Every import under ``src`` (a folder of top-level packages) that breaks the rules."""
    found: list[Violation] = []
    for path in sorted(src.rglob("*.py")):
        rel = path.relative_to(src)
        package = rel.parts[0]
        if package not in ALLOWED:
            continue
        module = ".".join(rel.with_suffix("").parts)
        for name, line, top in _imports(ast.parse(path.read_text(), str(path))):
            top_name = name.split(".")[0]
            if top_name.startswith("robostar") and not any(_within(name, a) for a in ANYONE):
                own = top_name == package
                ok = own or any(
                    _within(name, a) or _within(a, name)  # ``from pkg import sub`` forms
                    for a in ALLOWED[package]
                )
                if not ok:
                    found.append(Violation(module, line, name, f"{package} may not import it"))
            if package == CORE and top_name == "torch":
                found.append(Violation(module, line, name, "the core never imports torch"))
            is_node = path.name == "node.py" or path.name.endswith("_node.py")
            if top_name == "rclpy" and top and not is_node and package != APP:
                found.append(
                    Violation(module, line, name, "rclpy at module level outside a node / app")
                )
    return found

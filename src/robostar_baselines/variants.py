"""The variants of the paper's comparison and ablation tables (Tables 1-5, appendix A.6).

Every variant is the full model (next-scale (8, 4, 2, 1), FSQ tokens, SC + GCC, retrieval,
the small backbone) with exactly one factor changed, or one of the two baselines:

| variant        | differs from ``ours`` by                         | tables          |
|----------------|--------------------------------------------------|-----------------|
| ours           | -                                                | all             |
| single_scale   | divisors (1,)                                    | scale           |
| vq             | VQ-VAE tokenizer at the same compression          | quantizer       |
| neither        | no SC, no GCC                                    | sc_gcc          |
| gcc_only       | no SC                                            | sc_gcc          |
| sc_only        | no GCC                                           | sc_gcc          |
| no_retrieval   | no retrieval cues in the prompt                  | retrieval       |
| large          | the larger backbone / decoder                    | backbone        |
| soke           | SOKE-style flat AR over part-wise VQ tokens      | main            |
| progressive    | Progressive-Transformers continuous regression   | main            |
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from robostar_baselines.errors import BaselineConfigError

KINDS = ("next_scale", "soke", "progressive")


@dataclass(frozen=True)
class Variant:
    """One trained-and-evaluated configuration.

    Attributes:
        name: key in the results store.
        label: row label in the report.
        kind: ``"next_scale"`` (the generator), ``"soke"`` or ``"progressive"``.
        tokenizer: ``"fsq"``, ``"vq"`` or ``"none"`` (the continuous baseline).
        divisors: temporal divisors of the next-scale generator.
        self_conditioning, context_corruption, retrieval: the generator switches.
        size: ``"small"`` or ``"large"`` (see ``StudyConfig.sizes``).
    """

    name: str
    label: str
    kind: str = "next_scale"
    tokenizer: str = "fsq"
    divisors: tuple[int, ...] = (8, 4, 2, 1)
    self_conditioning: bool = True
    context_corruption: bool = True
    retrieval: bool = True
    size: str = "small"

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise BaselineConfigError(f"variant {self.name!r}: kind {self.kind!r} not in {KINDS}")
        if self.tokenizer not in ("fsq", "vq", "none"):
            raise BaselineConfigError(f"variant {self.name!r}: tokenizer {self.tokenizer!r}")
        if (self.kind == "progressive") != (self.tokenizer == "none"):
            raise BaselineConfigError(f"variant {self.name!r}: only 'progressive' has no tokens")
        if self.size not in ("small", "large"):
            raise BaselineConfigError(f"variant {self.name!r}: size {self.size!r}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["divisors"] = list(self.divisors)
        return d


OURS = Variant("ours", "Ours (next-scale, FSQ, SC+GCC, retrieval)")
VARIANTS: tuple[Variant, ...] = (
    OURS,
    replace(OURS, name="single_scale", label="Single-scale AR", divisors=(1,)),
    replace(OURS, name="vq", label="VQ-VAE tokens", tokenizer="vq"),
    replace(
        OURS, name="neither", label="Neither", self_conditioning=False, context_corruption=False
    ),
    replace(OURS, name="gcc_only", label="GCC only", self_conditioning=False),
    replace(OURS, name="sc_only", label="SC only", context_corruption=False),
    replace(OURS, name="no_retrieval", label="w/o Retrieval", retrieval=False),
    replace(OURS, name="large", label="Larger backbone", size="large"),
    Variant(
        "soke",
        "SOKE-style flat AR (VQ)",
        kind="soke",
        tokenizer="vq",
        divisors=(1,),
        self_conditioning=False,
        context_corruption=False,
    ),
    Variant(
        "progressive",
        "Progressive Transformers (PT)",
        kind="progressive",
        tokenizer="none",
        divisors=(),
        self_conditioning=False,
        context_corruption=False,
        retrieval=False,
    ),
)
BY_NAME: dict[str, Variant] = {v.name: v for v in VARIANTS}

# Report tables: (title, paper reference, [(row label, variant)]).
TABLES: dict[str, tuple[str, list[tuple[str, str]]]] = {
    "main": ("Comparison with the baselines (paper Table 1)", [
        ("PT", "progressive"), ("SOKE-style", "soke"), ("Ours", "ours"),
    ]),
    "scale": ("Effect of next-scale generation (paper Table 2)", [
        ("Single-scale AR", "single_scale"), ("Next-scale", "ours"),
    ]),
    "quantizer": ("FSQ vs VQ-VAE at a matched compression ratio (paper Table 3)", [
        ("FSQ", "ours"), ("VQ-VAE", "vq"),
    ]),
    "sc_gcc": ("Self-conditioning and generic context corruption (paper Table 4)", [
        ("Neither", "neither"), ("GCC only", "gcc_only"), ("SC only", "sc_only"),
        ("SC+GCC (ours)", "ours"),
    ]),
    "backbone": ("Backbone size (paper Table A.6, backbone)", [
        ("Small", "ours"), ("Large", "large"),
    ]),
    "retrieval": ("Sign retrieval (paper Table A.6, retrieval)", [
        ("w/o Retrieval", "no_retrieval"), ("w/ Retrieval", "ours"),
    ]),
}  # fmt: skip


def get_variant(name: str) -> Variant:
    """The variant called ``name`` (:class:`BaselineConfigError` lists the valid names)."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise BaselineConfigError(
            f"unknown variant {name!r}; choose from {sorted(BY_NAME)}"
        ) from None

"""How a token is chosen from the part logits at inference.

The paper decodes by deterministic argmax (appendix A.3, "Neither SC nor GCC is used during
inference, where deterministic argmax decoding is used for benchmark evaluation"); that stays
the default. The extensions here are the usual controls of autoregressive generators:

* ``temperature`` > 0 samples from ``softmax(logits / temperature)`` instead of the argmax;
* ``top_k`` > 0 restricts sampling to the k most likely codes of each part;
* ``guidance`` w != 1 is classifier-free guidance: ``l = l_uncond + w (l_cond - l_uncond)``
  with ``l_uncond`` the logits for an empty prompt and no cues (a model trained with
  ``Objective.uncond_prob`` > 0 knows that condition); w > 1 follows the text harder.
  The conditional and the unconditional sequence are decoded as one batch of 2B.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from robostar_generator.model.exceptions import GeneratorConfigError

__all__ = ["Sampling", "choose"]


@dataclass(frozen=True)
class Sampling:
    """Decoding controls (defaults: the paper's greedy argmax).

    Attributes:
        temperature: 0 = argmax; > 0 samples at this temperature.
        top_k: 0 = all codes; > 0 samples among the k most likely (with temperature > 0).
        guidance: classifier-free guidance scale w (1 = off).
        seed: seed of the sampling generator (``None``: torch's global generator).
    """

    temperature: float = 0.0
    top_k: int = 0
    guidance: float = 1.0
    seed: int | None = None

    def __post_init__(self) -> None:
        if not self.temperature >= 0 or self.top_k < 0 or not self.guidance > 0:
            raise GeneratorConfigError(
                f"sampling needs temperature >= 0, top_k >= 0, guidance > 0; got {self}"
            )

    @property
    def guided(self) -> bool:
        return self.guidance != 1.0

    @property
    def greedy(self) -> bool:
        return self.temperature == 0.0 and not self.guided


def choose(
    logits: torch.Tensor, sampling: Sampling | None, generator: torch.Generator | None = None
) -> torch.Tensor:
    """Token ids (B,) from one part's logits: (B, K), or (2B, K) with the unconditional half
    second when ``sampling.guided``."""
    if sampling is not None and sampling.guided:
        cond, uncond = logits.chunk(2, dim=0)
        logits = uncond + sampling.guidance * (cond - uncond)
    if sampling is None or sampling.temperature == 0.0:
        return logits.argmax(-1)
    scaled = logits.float() / sampling.temperature
    if sampling.top_k:
        kth = scaled.topk(min(sampling.top_k, scaled.shape[-1]), dim=-1).values[..., -1:]
        scaled = scaled.masked_fill(scaled < kth, float("-inf"))
    probs = torch.softmax(scaled, dim=-1)
    return torch.multinomial(probs, 1, generator=generator)[:, 0]

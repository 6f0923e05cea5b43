"""Self-conditioning (SC) and generic context corruption (GCC), appendix A.2 (sc_gcc).

Both touch only the *preceding-scale contexts* (the tokens a finer scale is conditioned on),
never the current-scale supervision, never padding, and never run at inference.

- SC: after the teacher-forced pass at scale m, one Bernoulli(p_SC) draw per sample decides
  whether the whole three-part ground-truth scale is replaced by the argmax predictions.
- GCC (after SC): every valid context token is independently replaced, with probability
  p_GCC, by a code drawn uniformly from its part vocabulary.
- Schedules by optimizer update s: rho(s; p_max, w, r) = 0 for s < w, else
  p_max min(1, (s - w) / r); SC = rho(s; 0.15, 2000, 6000), GCC = rho(s; 0.12, 1000, 5000).

The corrupted version of a completed scale is computed once and then used as context by
every finer scale.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from robostar_generator.model.exceptions import GeneratorConfigError


def schedule(step: int, p_max: float, warmup: int, ramp: int) -> float:
    """rho(s; p_max, w, r): 0 before the warm-up, then a linear ramp to p_max over r updates."""
    if step < 0:
        raise GeneratorConfigError(f"optimizer step must be >= 0, got {step}")
    if step < warmup:
        return 0.0
    if ramp <= 0:
        return p_max
    return p_max * min(1.0, (step - warmup) / ramp)


@dataclass
class ContextCorruption:
    """SC + GCC with their schedules; each switchable (the paper's Table 5 ablation)."""

    self_conditioning: bool = True
    context_corruption: bool = True
    sc_max: float = 0.15
    sc_warmup: int = 2000
    sc_ramp: int = 6000
    gcc_max: float = 0.12
    gcc_warmup: int = 1000
    gcc_ramp: int = 5000

    def p_sc(self, step: int) -> float:
        """SC probability at optimizer update ``step`` (0 when switched off)."""
        if not self.self_conditioning:
            return 0.0
        return schedule(step, self.sc_max, self.sc_warmup, self.sc_ramp)

    def p_gcc(self, step: int) -> float:
        """GCC probability at optimizer update ``step`` (0 when switched off)."""
        if not self.context_corruption:
            return 0.0
        return schedule(step, self.gcc_max, self.gcc_warmup, self.gcc_ramp)

    def __call__(
        self,
        truth: dict[str, torch.Tensor],
        predicted: dict[str, torch.Tensor],
        valid: torch.Tensor,
        vocab_sizes: dict[str, int],
        step: int,
        generator: torch.Generator | None = None,
    ) -> dict[str, torch.Tensor]:
        """Context tokens of one completed scale: SC, then GCC.

        Args:
            truth: ground-truth tokens {part: (B, L)}; predicted: teacher-forced argmax, same.
            valid: (B, L) bool, False at padding.
            vocab_sizes: {part: K_p}.
            step: optimizer update s for the schedules.

        Returns:
            New {part: (B, L)} tensors; padding positions equal ``truth`` there.
        """
        p_sc, p_gcc = self.p_sc(step), self.p_gcc(step)
        out = {p: t.clone() for p, t in truth.items()}
        if p_sc > 0.0:
            B = valid.shape[0]
            use = torch.rand(B, generator=generator, device="cpu").to(valid.device) < p_sc
            use = use[:, None] & valid  # one decision per sample, shared by all parts
            for p in out:
                out[p] = torch.where(use, predicted[p].to(out[p].dtype), out[p])
        if p_gcc > 0.0:
            for p in out:
                hit = torch.rand(valid.shape, generator=generator, device="cpu")
                hit = hit.to(valid.device) < p_gcc
                code = torch.randint(
                    vocab_sizes[p], valid.shape, generator=generator, device="cpu"
                ).to(valid.device)
                out[p] = torch.where(hit & valid, code, out[p])
        return out

"""The generator's training loop (appendix A.3, "Optimization details").

AdamW with two parameter groups (2e-5 for the pretrained backbone, 1e-4 for the newly
introduced modules), gradient clipping at 1.0, gradient accumulation to an effective batch
(micro-batch x accumulation x world size), bf16 autocast on CUDA, DistributedDataParallel
under torchrun (``robostar_training.distributed``), a JSON-lines loss log, validation by
generation every ``eval_every`` updates with early stopping after ``patience`` (10)
evaluations without improvement, the best checkpoint kept (``best/``, a loadable
:class:`SignGenerator`) and resumable state (``last.pt``).
"""

from __future__ import annotations

import contextlib
import math
import random
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from robostar_generator.model.config import PARTS
from robostar_training import distributed as dist_utils
from robostar_training.checkpoint import load_state, save_state
from robostar_training.dataset import TokenizedExample, collate
from robostar_training.errors import ResumeError, TrainError
from robostar_training.log import CurveLog, progress
from robostar_training.schedule import apply_lr, lr_factor
from robostar_training.validation import validate


@dataclass
class GeneratorTrainConfig:
    """Optimisation options.

    Attributes:
        out_dir: where ``log.jsonl``, ``last.pt`` and ``best/`` go.
        max_updates: optimizer updates (paper: at most 100,000).
        batch_size: micro-batch per process; grad_accum: micro-batches per update
            (effective batch = batch_size * grad_accum * world size; paper 192).
        lr_backbone, lr_new: 2e-5 and 1e-4 (paper).
        weight_decay, grad_clip, betas: AdamW and clipping (clip 1.0 as for the tokenizers).
        eval_every: updates between validations; patience: evaluations without improvement
            before stopping (paper 10); val_metric: "dtw_jpe" or "loss"; val_max: validation
            sentences scored (first n).
        log_every: updates between log lines.
        seed: data order, dropout and corruption seed (per rank: seed + rank).
        amp: bf16 autocast when on CUDA.
        resume: continue from ``out_dir/last.pt`` when present.
        lr_schedule: ``"constant"`` (the paper states none) or ``"cosine"`` (decay to
            ``min_lr_ratio`` at ``max_updates``); warmup_updates: linear warm-up.
        ckpt_every: updates between ``last.pt`` saves (also at every evaluation; 0 = only then).
        schedule_offset: updates added to the step that the self-conditioning and
            context-corruption ramps see (paper A.3), so a warm start from a checkpoint trained
            for N updates continues them where they were (pass N) instead of restarting them
            at 0; the lr schedule still starts fresh.
    """

    out_dir: str = "runs/generator"
    max_updates: int = 100_000
    batch_size: int = 32
    grad_accum: int = 1
    lr_backbone: float = 2e-5
    lr_new: float = 1e-4
    weight_decay: float = 0.01
    grad_clip: float = 1.0
    betas: tuple[float, float] = (0.9, 0.999)
    eval_every: int = 500
    patience: int = 10
    val_metric: str = "dtw_jpe"
    val_max: int = 64
    log_every: int = 10
    seed: int = 0
    amp: bool = True
    resume: bool = True
    progress: bool = True
    lr_schedule: str = "constant"
    warmup_updates: int = 0
    min_lr_ratio: float = 0.1
    ckpt_every: int = 0
    schedule_offset: int = 0


class Trainer:
    """Train a :class:`~robostar_generator.model.SignGenerator` on tokenised examples.

    Args:
        generator: the model (its ``network`` is trained, its tokenizer stays frozen).
        train, val: tokenised examples (``val`` may be empty: no validation, no early stop).
        config: :class:`GeneratorTrainConfig`.
        val_references: the raw validation motions to score generations against (default: the
            tokenizer's reconstruction of the validation tokens).
    """

    def __init__(
        self,
        generator,
        train: Sequence[TokenizedExample],
        val: Sequence[TokenizedExample],
        config: GeneratorTrainConfig,
        *,
        val_references: Sequence[np.ndarray] | None = None,
    ) -> None:
        if not train:
            raise TrainError("the training split is empty")
        if config.val_metric not in ("dtw_jpe", "loss"):
            raise TrainError(f"val_metric={config.val_metric!r}; expected 'dtw_jpe' or 'loss'")
        if config.batch_size < 1 or config.grad_accum < 1:
            raise TrainError(f"batch_size={config.batch_size}, grad_accum={config.grad_accum}")
        if config.schedule_offset < 0:
            raise TrainError(f"schedule_offset={config.schedule_offset} must be >= 0")
        self.info = dist_utils.setup_distributed()
        self.generator = generator
        self.config = config
        self.out = Path(config.out_dir)
        self.device = self.info.device
        generator.network.to(self.device)
        if hasattr(generator.tokenizer, "to"):
            generator.tokenizer.to(self.device)
        self.train_set = list(train)
        self.val_set = list(val)[: config.val_max]
        # raw (T, 133) motions the generations are scored against (default: the tokenizer's
        # reconstruction of the validation tokens)
        self.val_references = (
            None if val_references is None else list(val_references)[: config.val_max]
        )
        net = generator.network
        # a frozen backbone's weights have requires_grad=False and stay out of the optimiser
        pre = [p for p in net.backbone.pretrained_parameters() if p.requires_grad]
        groups = [
            {"params": [p for p in net.new_parameters() if p.requires_grad], "lr": config.lr_new}
        ]
        if pre:
            groups.append({"params": pre, "lr": config.lr_backbone})
        self.optimizer = torch.optim.AdamW(
            groups, betas=config.betas, weight_decay=config.weight_decay
        )
        self.model = net
        if self.info.world_size > 1:
            self.model = torch.nn.parallel.DistributedDataParallel(net, find_unused_parameters=True)
        self.step = 0
        self.best = math.inf
        self.bad_evals = 0
        self.history: list[dict] = []
        self._curves: CurveLog | None = None
        self._resumed_step: int | None = None  # the step of last.pt this run resumed from
        rank = self.info.rank
        self.rng = random.Random(config.seed + rank)
        self.torch_gen = torch.Generator().manual_seed(config.seed + rank)
        torch.manual_seed(config.seed + rank)
        if config.resume and (self.out / "last.pt").is_file():
            self._load_state()

    # --- data --------------------------------------------------------------------------
    def _batches(self):
        """Endless shuffled micro-batches of this rank's shard."""
        cfg = self.config
        shard = list(range(self.info.rank, len(self.train_set), self.info.world_size))
        while True:
            self.rng.shuffle(shard)
            for s in range(0, max(1, len(shard) - cfg.batch_size + 1), cfg.batch_size):
                chunk = [self.train_set[i] for i in shard[s : s + cfg.batch_size]]
                gcfg, obj = self.generator.config, self.generator.objective
                memory = gcfg.retrieval and gcfg.retrieval_memory
                yield collate(
                    chunk,
                    prompt=lambda t: self.generator.prompt(t)[0],
                    retrieval_dropout=obj.retrieval_dropout,
                    rng=self.rng,
                    cues=self.generator.cue_list if memory else None,
                    tokens_per_cue=gcfg.retrieval_tokens,
                    uncond_prob=obj.uncond_prob,
                )

    # --- loop --------------------------------------------------------------------------
    def fit(self) -> dict:
        """Train until ``max_updates`` or early stopping; returns a summary dict."""
        cfg = self.config
        main = self.info.is_main
        if main:
            self.out.mkdir(parents=True, exist_ok=True)
        batches = self._batches()
        net = self.generator.network
        bar = progress(cfg.max_updates, "train", enabled=main and cfg.progress, initial=self.step)
        t0 = time.perf_counter()
        stopped = False
        while self.step < cfg.max_updates and not stopped:
            net.train()
            logs = self._update(batches)
            self.step += 1
            bar.update(1)
            if main and (self.step % cfg.log_every == 0 or self.step == 1):
                logs |= {"step": self.step, "sec": round(time.perf_counter() - t0, 2)}
                self._log(logs)
                bar.set_postfix(loss=f"{logs['loss']:.3f}")
            if self.val_set and (self.step % cfg.eval_every == 0 or self.step == cfg.max_updates):
                stopped = self._evaluate()
            elif main and cfg.ckpt_every and self.step % cfg.ckpt_every == 0:
                self._save_state()
        bar.close()
        if main:
            self._save_state()
        dist_utils.barrier()
        return {"step": self.step, "best": self.best, "history": self.history, "stopped": stopped}

    def _update(self, batches) -> dict:
        cfg = self.config
        net = self.generator.network
        totals: dict[str, float] = {}
        for micro in range(cfg.grad_accum):
            batch = next(batches).to(self.device)
            sync = micro == cfg.grad_accum - 1 or self.info.world_size == 1
            ctx = self.model.no_sync() if not sync else contextlib.nullcontext()
            with ctx, dist_utils.autocast_context(self.device, enabled=cfg.amp):
                out = self.model(
                    batch.prompts,
                    batch.scales,
                    batch.lengths,
                    step=self.step + cfg.schedule_offset,
                    generator=self.torch_gen,
                    cues=batch.cues,
                )
                (out.total / cfg.grad_accum).backward()
            totals["loss"] = totals.get("loss", 0.0) + float(out.total.detach()) / cfg.grad_accum
            for p in PARTS:
                k = f"ce_finest_{p}"
                totals[k] = (
                    totals.get(k, 0.0) + float(out.token_ce[-1][p].detach()) / cfg.grad_accum
                )
            totals["length"] = (
                totals.get("length", 0.0) + float(out.length.detach()) / cfg.grad_accum
            )
            totals["contrastive"] = (
                totals.get("contrastive", 0.0) + float(out.contrastive.detach()) / cfg.grad_accum
            )
        if cfg.grad_clip > 0:
            totals["grad_norm"] = float(
                torch.nn.utils.clip_grad_norm_(net.parameters(), cfg.grad_clip)
            )
        factor = lr_factor(
            self.step,
            total=cfg.max_updates,
            warmup=cfg.warmup_updates,
            kind=cfg.lr_schedule,
            min_ratio=cfg.min_lr_ratio,
        )
        apply_lr(self.optimizer, factor)
        totals["lr_factor"] = factor
        self.optimizer.step()
        self.optimizer.zero_grad(set_to_none=True)
        ramp_step = self.step + self.config.schedule_offset  # the step the ramps saw
        totals["p_sc"] = net.corruption.p_sc(ramp_step)
        totals["p_gcc"] = net.corruption.p_gcc(ramp_step)
        return totals

    def _evaluate(self) -> bool:
        """Validate on rank 0, save the best, decide (and broadcast) early stopping."""
        stop = torch.zeros(1)
        if self.info.is_main:
            res = validate(
                self.generator,
                self.val_set,
                metric=self.config.val_metric,
                references=self.val_references,
            )
            improved = res.metric < self.best
            if improved:
                self.best, self.bad_evals = res.metric, 0
                self.generator.save(self.out / "best")
            else:
                self.bad_evals += 1
            row = {
                "step": self.step,
                "eval": res.details,
                "metric": res.metric,
                "metric_name": res.metric_name,
                "best": self.best,
                "improved": improved,
            }
            self.history.append(row)
            self._log(row)
            self._save_state()
            stop[0] = float(self.bad_evals >= self.config.patience)
        if dist_utils.is_distributed():
            torch.distributed.broadcast(stop, src=0)
        return bool(stop[0])

    # --- persistence ---------------------------------------------------------------------
    def _log(self, row: dict) -> None:
        if self._curves is None:  # a resumed run continues its curve from its checkpoint's step
            resumed = self._resumed_step is not None
            self._curves = CurveLog(
                self.out / "log.jsonl", resume=resumed, upto_step=self._resumed_step
            )
        self._curves.write(row)

    def _save_state(self) -> None:
        state = {
            "network": self.generator.network.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "step": self.step,
            "best": self.best,
            "bad_evals": self.bad_evals,
            "history": self.history,
            "rng": self.rng.getstate(),
            "torch_gen": self.torch_gen.get_state(),
            "config": asdict(self.config),
        }
        save_state(self.out / "last.pt", state)

    def _load_state(self) -> None:
        try:
            state = load_state(self.out / "last.pt", required=("network", "optimizer", "step"))
            if state is None:
                raise OSError("the file disappeared")
            self.generator.network.load_state_dict(state["network"])
            self.optimizer.load_state_dict(state["optimizer"])
        except (ResumeError, KeyError, RuntimeError, OSError) as exc:
            raise TrainError(f"cannot resume from {self.out / 'last.pt'}: {exc}") from None
        self.step, self.best = int(state["step"]), float(state["best"])
        self._resumed_step = self.step
        self.bad_evals, self.history = int(state["bad_evals"]), list(state["history"])
        self.rng.setstate(state["rng"])
        self.torch_gen.set_state(state["torch_gen"])

"""The retargeter: 133-D human sign motion -> G1 + 20-DoF hands joint reference trajectory.

Pipeline per frame (paper sec. 3.3, app. A.4): SMPL-X FK -> torso-centred, morphology-
scaled elbow/wrist/orientation targets (:mod:`targets`) -> arm QP (:mod:`arm`) and, in
parallel, palm-normalised hand vector retargeting (:mod:`hand`) -> clamping, temporal
smoothing, velocity limiting. The face channels (jaw, expression) are dropped: the robot has
no face (stated in every report).

Two entry points share the state (warm start, temporal terms, blending):

* :meth:`Retargeter.retarget` for a whole motion (hands vectorised over frames from
  several starts, one solution branch per frame chosen by dynamic programming; zero-phase
  smoothing);
* :meth:`Retargeter.retarget_frame` for streaming frames (causal), with
  :meth:`Retargeter.reset` (``blend_from=``) at sentence boundaries.

Bad input never raises from the solver: non-finite frames hold the last valid pose, QP
failures keep the previous solution, unreachable targets are solved as well as possible and
reported; only malformed input (wrong shape) raises :class:`TargetShapeError`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.ndimage import gaussian_filter1d

from robostar_core.motion import layout
from robostar_core.motion.fk import BuiltinSkeleton
from robostar_core.motion.motion import Motion, check_fps
from robostar_retarget.arm import ArmIK, ArmIKConfig
from robostar_retarget.errors import ConfigError, TargetShapeError
from robostar_retarget.hand import (
    HandModel,
    HandRetargetConfig,
    HandRetargeter,
    select_branches,
)
from robostar_retarget.hand_collision import segments
from robostar_retarget.robot import (
    N_FINGERS,
    SIDES,
    RobotSpec,
    compile_mjspec,
    load_mjspec,
    load_robot,
)
from robostar_retarget.targets import ArmAnchors, HumanTargets, targets_from_fk
from robostar_retarget.trajectory import JointTrajectory, RetargetReport
from robostar_retarget.two_hand import TwoHandLimit


@dataclass(frozen=True)
class RetargetConfig:
    """Options of the whole retargeter.

    Attributes:
        arm: the arm QP options.
        hand: the hand vector-retargeting options.
        hands: retarget the hands (False: hands held at their neutral pose).
        smoothing_sigma: std of the zero-phase Gaussian smoothing of an offline trajectory
            [frames]; 0 disables it.
        blend_frames: frames over which the output blends from ``reset(blend_from=...)``.
        settle_iterations: QP iterations for the first valid frame after a reset, without a
            velocity limit (the solver state jumps to the first pose; the output is still
            blended/rate-limited from ``blend_from`` when one is given).
        unreachable_tolerance: elbow/wrist residual above which a frame is reported
            unreachable [m].
    """

    arm: ArmIKConfig = field(default_factory=ArmIKConfig)
    hand: HandRetargetConfig = field(default_factory=HandRetargetConfig)
    hands: bool = True
    smoothing_sigma: float = 1.0
    settle_iterations: int = 30
    blend_frames: int = 12
    unreachable_tolerance: float = 0.05

    def __post_init__(self) -> None:
        if not np.isfinite(self.smoothing_sigma) or self.smoothing_sigma < 0:
            raise ConfigError(f"smoothing_sigma must be >= 0, got {self.smoothing_sigma!r}")
        if self.blend_frames < 0:
            raise ConfigError(f"blend_frames must be >= 0, got {self.blend_frames!r}")
        if self.settle_iterations < 1:
            raise ConfigError(f"settle_iterations must be >= 1, got {self.settle_iterations!r}")


@dataclass
class FrameResult:
    """One streamed frame.

    Attributes:
        positions: (n,) joint reference [rad] (spec order); velocities: (n,) [rad/s].
        valid: False if the input frame was non-finite (the last pose was held).
        qp_failed: the arm QP failed (the previous solution was kept); message says why.
        elbow_error, wrist_error: (2,) residuals [m]; wrist_orientation_error: (2,) [rad].
    """

    positions: np.ndarray
    velocities: np.ndarray
    valid: bool
    qp_failed: bool
    message: str
    elbow_error: np.ndarray
    wrist_error: np.ndarray
    wrist_orientation_error: np.ndarray


def geodesic_angle(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """(..., 3, 3) x (..., 3, 3) -> (...) rotation angle of ``R_a^T R_b`` [rad]."""
    tr = np.einsum("...ij,...ij->...", R_a, R_b)
    return np.arccos(np.clip((tr - 1.0) / 2.0, -1.0, 1.0))


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


class Retargeter:
    """Human sign motion -> robot joint references (see the module docstring).

    Args:
        spec: the robot spec (from :func:`robot.load_robot`); default: the embedded robot.
        model: the full robot model matching ``spec`` (default: loaded from ``spec.source``).
        config: options.
        skeleton: FK backend with ``forward((T, 133)) -> FKResult`` (default:
            ``BuiltinSkeleton()``; pass ``robostar.smplx_skeleton.SmplxSkeleton(...)`` with
            real SMPL-X files).
    """

    def __init__(
        self,
        spec: RobotSpec | None = None,
        *,
        model: mujoco.MjModel | None = None,
        config: RetargetConfig | None = None,
        skeleton: object | None = None,
    ) -> None:
        if spec is None:
            model, spec = load_robot()
        if model is None:
            model = compile_mjspec(load_mjspec(spec.source, fix_base=spec.fix_base), spec.source)
        self.spec = spec
        self.model = model
        self.config = cfg = config or RetargetConfig()
        self.skeleton = skeleton or BuiltinSkeleton()
        self.hands: dict[str, HandRetargeter] = {}
        self.hand_index: dict[str, np.ndarray] = {}
        for side in SIDES:
            if cfg.hands and spec.has_hand(side):
                hand = HandModel(model, spec, side)
                self.hands[side] = HandRetargeter(hand, cfg.hand)
                self.hand_index[side] = spec.group_indices(f"{side}_hand")
        bound = max((_envelope_bound(h.hand) for h in self.hands.values()), default=None)
        self.arm = (
            ArmIK(spec, cfg.arm) if bound is None else ArmIK(spec, cfg.arm, envelope_rbound=bound)
        )
        self.anchors = ArmAnchors.from_model(self.arm.model, spec)
        self._mirror_batch = len(self.hands) == 2 and _is_mirror(
            self.hands["left"].hand, self.hands["right"].hand
        )
        self.neutral = spec.clamp(np.zeros(spec.n))
        self.neutral[self.arm.spec_index] = self.arm.nominal
        self._clearance: tuple[TwoHandLimit, mujoco.MjData] | None = None  # hands_clearance's
        self.reset()

    def _solve_hand_sequences(self, kp: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """(T, 2, 21, 3) keypoints of consecutive frames -> {side: (q (T, 20), tip_err (T, 5))}.

        Candidates of both hands are computed in one mirrored batch when possible; the
        branch choice (:func:`hand.select_branches`) runs per hand.
        """
        T = kp.shape[0]
        start = {s: self._q_solved[self.hand_index[s]] for s in self.hands}
        if not self._mirror_batch:
            return {
                s: self.hands[s].solve_sequence(kp[:, SIDES.index(s)], q_start=start[s])
                for s in self.hands
            }
        both = np.concatenate([kp[:, 0] * np.array([1.0, -1.0, 1.0]), kp[:, 1]])
        solver = self.hands["right"]
        Q, C, E = solver.candidates(both)
        out = {}
        for i, side in enumerate(SIDES):
            sl = slice(i * T, (i + 1) * T)
            k = select_branches(
                Q[:, sl], C[:, sl], solver.config.branch_weight, q_start=start[side]
            )
            t = np.arange(T)
            out[side] = (Q[:, sl][k, t], E[:, sl][k, t])
        return out

    def _solve_hands(
        self,
        kp: np.ndarray,
        *,
        q_init: dict[str, np.ndarray] | None = None,
        q_prev: dict[str, np.ndarray] | None = None,
        select: str = "iterate",
    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Solve (B, 2, 21, 3) keypoints for every present hand -> {side: (q (B,20), err)}.

        When the left hand is the exact mirror of the right (the embedded model), both are
        solved in one batch on the right hand with the left keypoints mirrored (y -> -y):
        joint angles are the same under the mirror.
        """
        solvers = self.hands
        sides = [s for s in SIDES if s in self.hands]
        if not self._mirror_batch:
            return {
                s: solvers[s].solve(
                    kp[:, SIDES.index(s)],
                    q_init=None if q_init is None else q_init[s],
                    q_prev=None if q_prev is None else q_prev[s],
                    select=select,
                )
                for s in sides
            }
        B = kp.shape[0]
        mirrored = kp[:, 0] * np.array([1.0, -1.0, 1.0])
        both = np.concatenate([mirrored, kp[:, 1]])

        def stack(d: dict[str, np.ndarray] | None) -> np.ndarray | None:
            if d is None:
                return None
            return np.concatenate([np.broadcast_to(d[s], (B, 20)) for s in SIDES])

        q, err = solvers["right"].solve(
            both, q_init=stack(q_init), q_prev=stack(q_prev), select=select
        )
        return {"left": (q[:B], err[:B]), "right": (q[B:], err[B:])}

    # ------------------------------------------------------------------ state
    def reset(
        self, blend_from: np.ndarray | None = None, *, blend_frames: int | None = None
    ) -> None:
        """Start a new sentence.

        Args:
            blend_from: (n,) joint positions the robot is at [rad] (e.g. the last reference of
                the previous sentence). The solvers warm start from it and the output blends
                from it to the new solution over ``blend_frames`` frames (smoothstep). None:
                start from the neutral posture without blending.
            blend_frames: override of ``config.blend_frames``.
        """
        self._settle = True  # the first valid frame is solved to convergence
        self._has_pose = blend_from is not None  # output rate-limited from a known pose
        if blend_from is None:
            start = self.neutral.copy()
            self._blend_left = 0
        else:
            start = np.asarray(blend_from, dtype=float)
            if start.shape != (self.spec.n,) or not np.isfinite(start).all():
                raise TargetShapeError(
                    f"blend_from must be finite with shape ({self.spec.n},), got {start.shape}"
                )
            start = self.spec.clamp(start)
            self._blend_left = self.config.blend_frames if blend_frames is None else blend_frames
        self._blend_from = start.copy()
        self._blend_total = max(self._blend_left, 1)
        self._q = start.copy()  # last output (n,)
        self._q_solved = start.copy()  # last solver result (n,)
        self.arm.reset(start[self.arm.spec_index])

    # ------------------------------------------------------------------ targets
    def targets(self, data: np.ndarray) -> HumanTargets:
        """(T, 133) motion (may hold non-finite frames) -> :class:`HumanTargets`."""
        data = np.asarray(data, dtype=np.float32)
        if data.ndim != 2 or data.shape[1] != layout.DIM or data.shape[0] == 0:
            raise TargetShapeError(f"motion must have shape (T>=1, {layout.DIM}), got {data.shape}")
        T = data.shape[0]
        valid = np.isfinite(data).all(axis=1)
        elbow = np.full((T, 2, 3), np.nan)
        wrist = np.full((T, 2, 3), np.nan)
        rot = np.full((T, 2, 3, 3), np.nan)
        hand = np.full((T, 2, 21, 3), np.nan)
        if valid.any():
            fk = self.skeleton.forward(data[valid])
            tg = targets_from_fk(fk, self.anchors, hands=True)
            elbow[valid], wrist[valid], rot[valid], hand[valid] = (
                tg.elbow, tg.wrist, tg.wrist_rotation, tg.hand,
            )  # fmt: skip
        return HumanTargets(elbow=elbow, wrist=wrist, wrist_rotation=rot, hand=hand, valid=valid)

    # ------------------------------------------------------------------ offline
    def retarget(
        self,
        motion: Motion | np.ndarray,
        *,
        fps: float | None = None,
        blend_from: np.ndarray | None = None,
    ) -> JointTrajectory:
        """Retarget a whole motion.

        Args:
            motion: a :class:`Motion`, or a raw (T, 133) array (which may hold non-finite
                frames: they hold the last valid pose and are reported).
            fps: frame rate of a raw array [frames/s] (default: the motion's, or 24).
            blend_from: (n,) pose to start from and blend out of (sentence boundary).
        """
        if isinstance(motion, Motion):
            data, rate = motion.data, motion.fps
        else:
            data, rate = np.asarray(motion), layout.DEFAULT_FPS
        rate = check_fps(fps if fps is not None else rate)
        return self.retarget_targets(self.targets(data), fps=rate, blend_from=blend_from)

    def retarget_targets(
        self, targets: HumanTargets, *, fps: float, blend_from: np.ndarray | None = None
    ) -> JointTrajectory:
        """Retarget precomputed task-space targets (offline, zero-phase smoothing)."""
        fps = check_fps(fps)
        self.reset(blend_from)
        T, n = targets.n_frames, self.spec.n
        report = RetargetReport(n_frames=T, hands={s: s in self.hands for s in SIDES})
        valid = targets.valid
        report.nan_frames = [int(t) for t in np.flatnonzero(~valid)]
        q = np.empty((T, n))
        q[:] = self._q_solved
        iters = np.zeros(T, dtype=int)
        # hands first (they live in their palm frames): per-frame candidates (batch), then one
        # branch per frame by dynamic programming; the arm QP then sees each frame's fingers
        tip_err = np.full((T, 2, 5), np.nan) if self.hands else None
        if targets.hand is not None and valid.any() and self.hands:
            sol = self._solve_hand_sequences(targets.hand[valid])
            rows = np.flatnonzero(valid)
            for side, (q_h, err) in sol.items():
                idx = self.hand_index[side]
                q[rows[:, None], idx[None, :]] = q_h
                tip_err[valid, SIDES.index(side)] = err
                last = self._q_solved[idx]  # hold the hands on invalid frames, too
                for t in range(T):
                    if valid[t]:
                        last = q[t, idx]
                    else:
                        q[t, idx] = last
        cur = self._q_solved.copy()
        arm_idx = self.arm.spec_index
        seg = self._hand_segments(q)  # every frame's fingers at once
        for t in range(T):
            if valid[t]:
                # the envelopes cover the hand's motion into this frame (from the last one)
                self._fit_envelopes(
                    q[t],
                    {side: s[t] for side, s in seg.items()},
                    also={side: s[max(t - 1, 0)] for side, s in seg.items()},
                )
                sol = self._solve_arm(
                    targets.elbow[t], targets.wrist[t], targets.wrist_rotation[t], fps
                )
                iters[t] = sol.iterations
                if sol.failed:
                    report.qp_failures.append((t, sol.message))
                cur[arm_idx] = sol.q
            q[t, arm_idx] = cur[arm_idx]
        positions = self._finish(q, fps)
        self._q = positions[-1].copy()
        self._q_solved = q[-1].copy()
        velocities = (
            np.gradient(positions, 1.0 / fps, axis=0) if T > 1 else np.zeros_like(positions)
        )
        self._fill_errors(report, positions, targets, iters, tip_err)
        return JointTrajectory(
            names=self.spec.joint_names,
            positions=positions,
            velocities=velocities,
            fps=fps,
            report=report,
        )

    def _finish(self, q: np.ndarray, fps: float) -> np.ndarray:
        """Blend from the reset pose, smooth (zero phase), clamp, velocity-limit, separate
        fingers the smoothing or the limit moved into each other."""
        cfg = self.config
        T = q.shape[0]
        if self._blend_left > 0:
            k = np.arange(T)
            s = _smoothstep((k + 1) / self._blend_total)[:, None]
            q = self._blend_from + s * (q - self._blend_from)
        if cfg.smoothing_sigma > 0 and T > 1:
            q = gaussian_filter1d(q, cfg.smoothing_sigma, axis=0, mode="nearest")
        q = self.spec.clamp(q)
        step = self.spec.velocity_limits / fps
        out = np.empty_like(q)
        prev = self._q if self._has_pose else q[0]
        self._has_pose = True
        for t in range(T):
            cur = self.spec.clamp(prev + np.clip(q[t] - prev, -step, step))
            prev = self._separate_hands(cur[None], prev, step)[0]
            out[t] = prev
        return self.spec.clamp(out)

    def _fill_errors(
        self,
        report: RetargetReport,
        positions: np.ndarray,
        targets: HumanTargets,
        iters: np.ndarray,
        tip_err: np.ndarray | None,
    ) -> None:
        fr = self.arm.frames(positions[:, self.arm.spec_index])
        e_el = np.linalg.norm(fr["elbow"] - targets.elbow, axis=-1)
        e_wr = np.linalg.norm(fr["wrist"] - targets.wrist, axis=-1)
        e_or = geodesic_angle(fr["wrist_rotation"], targets.wrist_rotation)
        invalid = ~targets.valid
        for e in (e_el, e_wr, e_or):
            e[invalid] = np.nan
        report.elbow_error, report.wrist_error = e_el, e_wr
        report.wrist_orientation_error = e_or
        report.hand_tip_error = tip_err
        report.iterations = iters
        worst = np.where(targets.valid, np.fmax(e_el, e_wr).max(axis=1, initial=0.0), 0.0)
        tol = self.config.unreachable_tolerance
        report.unreachable_frames = [int(t) for t in np.flatnonzero(worst > tol)]

    # ------------------------------------------------------------------ streaming
    def warm_up(self) -> float:
        """Solve one rest-pose frame, then :meth:`reset`; returns the time it took [s].

        The first solve of a process compiles the numba hand kernel (about 8 s on this
        project's 2-core CI machine when numba's on-disk cache is empty, i.e. on a fresh
        checkout) and builds the QP problem. A node calls this at startup so that the first
        sentence is not seconds late. It leaves no state behind: the next sentence starts as
        it would on a fresh retargeter.
        """
        t0 = time.perf_counter()
        self.retarget_frame(np.zeros(layout.DIM, dtype=np.float32))
        self.reset()
        return time.perf_counter() - t0

    def retarget_frame(
        self, frame: np.ndarray | HumanTargets, *, fps: float = layout.DEFAULT_FPS
    ) -> FrameResult:
        """Retarget one streamed frame (causal: warm start and temporal terms from the state).

        Args:
            frame: a (133,) motion frame (non-finite values allowed: the pose is held) or a
                single-frame :class:`HumanTargets`.
            fps: the stream's frame rate [frames/s].
        """
        fps = check_fps(fps)
        if isinstance(frame, HumanTargets):
            if frame.n_frames != 1:
                raise TargetShapeError(f"retarget_frame takes one frame, got {frame.n_frames}")
            tg = frame
        else:
            x = np.asarray(frame, dtype=np.float32)
            if x.shape != (layout.DIM,):
                raise TargetShapeError(f"a frame must have shape ({layout.DIM},), got {x.shape}")
            tg = self.targets(x[None])
        return self._retarget_step(tg, 0, fps)

    def retarget_frames(
        self, frames: np.ndarray, *, fps: float = layout.DEFAULT_FPS
    ) -> list[FrameResult]:
        """Retarget consecutive streamed frames, (T, 133), as :meth:`retarget_frame` would one
        by one (same results), with the task-space targets of the chunk computed at once."""
        fps = check_fps(fps)
        tg = self.targets(np.asarray(frames, dtype=np.float32))
        return [self._retarget_step(tg, t, fps) for t in range(tg.n_frames)]

    def _retarget_step(self, tg: HumanTargets, t: int, fps: float) -> FrameResult:
        """One causal step on frame ``t`` of ``tg``."""
        nan2 = np.full(2, np.nan)
        if not tg.valid[t]:
            out = self._emit(self._q_solved, fps)
            return FrameResult(out, np.zeros_like(out), False, False, "non-finite frame held",
                               nan2, nan2.copy(), nan2.copy())  # fmt: skip
        q = self._q_solved.copy()
        hands_out = None
        if tg.hand is not None and self.hands:  # hands first: the arm QP sees their pose
            prev = {s: self._q_solved[self.hand_index[s]] for s in self.hands}
            hands = self._solve_hands(tg.hand[t : t + 1], q_prev=prev, select="evaluate")
            for side, (q_h, _) in hands.items():
                q[self.hand_index[side]] = q_h[0]
            # the output stage's fingers (they do not depend on the arms): the arm QP keeps
            # the other hand off the fingers that are sent, and off the last ones sent
            hands_out = self._output_hands(q, fps)
            seg = self._hand_segments(np.stack([hands_out, self._q]))
            self._fit_envelopes(
                q,
                {side: s[0] for side, s in seg.items()},
                also={side: s[1] for side, s in seg.items()},
            )
        sol = self._solve_arm(tg.elbow[t], tg.wrist[t], tg.wrist_rotation[t], fps)
        q[self.arm.spec_index] = sol.q
        self._q_solved = q
        had_pose = self._has_pose
        prev = self._q.copy()
        out = self._emit(q, fps, hands=hands_out)
        if not had_pose:
            prev = out  # no pose before the first frame: report zero velocity
        fr = self.arm.frames(out[self.arm.spec_index][None])
        return FrameResult(
            positions=out,
            velocities=(out - prev) * fps,
            valid=True,
            qp_failed=sol.failed,
            message=sol.message,
            elbow_error=np.linalg.norm(fr["elbow"][0] - tg.elbow[t], axis=-1),
            wrist_error=np.linalg.norm(fr["wrist"][0] - tg.wrist[t], axis=-1),
            wrist_orientation_error=geodesic_angle(fr["wrist_rotation"][0], tg.wrist_rotation[t]),
        )

    def _solve_arm(self, elbow, wrist, rotation, fps: float):
        """Arm QP for one frame; the first valid frame after a reset is settled."""
        if self._settle:
            self._settle = False
            return self.arm.solve(
                elbow, wrist, rotation, 1.0, max_iterations=self.config.settle_iterations
            )
        return self.arm.solve(elbow, wrist, rotation, 1.0 / fps)

    def _rate_limited(self, q: np.ndarray, fps: float, prev: np.ndarray) -> np.ndarray:
        """Output stage without the finger separation: blend, clamp, velocity-limit from
        ``prev`` (no state change)."""
        if self._blend_left > 0:
            k = self._blend_total - self._blend_left + 1
            s = float(_smoothstep(np.array(k / self._blend_total)))
            q = self._blend_from + s * (q - self._blend_from)
        q = self.spec.clamp(q)
        step = self.spec.velocity_limits / fps
        return self.spec.clamp(prev + np.clip(q - prev, -step, step))

    def _output_hands(self, q: np.ndarray, fps: float) -> np.ndarray:
        """The pose whose hand joints are what :meth:`_emit` will send for ``q``'s hands (its
        other joints are not: the arms are solved after)."""
        prev = self._q if self._has_pose else self.spec.clamp(q)
        out = self._rate_limited(q, fps, prev)
        return self._separate_hands(out[None], prev, self.spec.velocity_limits / fps)[0]

    def _emit(self, q: np.ndarray, fps: float, *, hands: np.ndarray | None = None) -> np.ndarray:
        """Causal output stage: blend, clamp, velocity-limit, separate the fingers (or take
        the hand joints of ``hands``, :meth:`_output_hands` of the same ``q``); updates the
        output state."""
        if not self._has_pose:  # nothing known before the first frame: no rate limit
            self._q = self.spec.clamp(q)
            self._has_pose = True
        out = self._rate_limited(q, fps, self._q)
        if hands is None:
            out = self._separate_hands(out[None], self._q, self.spec.velocity_limits / fps)[0]
        else:
            for idx in self.hand_index.values():
                out[idx] = hands[idx]
        if self._blend_left > 0:
            self._blend_left -= 1
        self._q = out
        return out.copy()

    def _hand_segments(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """{side: (T, 5, 4, 2, 3)} phalanx segments [m, palm frame] of (T, n) poses."""
        return {
            side: segments(solver.hand.forward(q[:, self.hand_index[side]]))
            for side, solver in self.hands.items()
        }

    def _fit_envelopes(
        self,
        q: np.ndarray,
        seg: dict[str, np.ndarray] | None = None,
        *,
        also: dict[str, np.ndarray] | None = None,
    ) -> None:
        """Resize the arm QP's hand proxies to the hand joints of the (n,) pose ``q`` (or to
        its precomputed (5, 4, 2, 3) segments ``seg`` per side), and to cover the segments
        ``also`` as well (the hand's pose a frame earlier: the fingers move on the way, and
        the output stage may take the hand around rather than straight, see
        :meth:`HandRetargeter.plan_step`)."""
        if seg is None:
            seg = {side: s[0] for side, s in self._hand_segments(q[None]).items()}
        for side, solver in self.hands.items():
            radius = float(solver.hand.collision.radii.max())
            poses = [seg[side]] + ([also[side]] if also is not None else [])
            fingers = np.concatenate([p[1:, 1:].reshape(-1, 3) for p in poses])
            thumb = np.concatenate([p[0, 1:].reshape(-1, 3) for p in poses])
            self.arm.set_hand_envelope(side, fingers, thumb, radius)
            # between the hands: every phalanx of both poses; a part is one finger in one pose
            self.arm.set_hand_segments(side, *self._capsules(side, poses))

    def _capsules(self, side: str, poses: list[np.ndarray]) -> tuple[np.ndarray, ...]:
        """A hand's phalanx capsules of its (5, 4, 2, 3) segments ``poses`` as
        :meth:`TwoHandLimit.set_hand` takes them: axes (N, 2, 3), radii (N,), part (N,) (one
        finger in one pose), primary (N,) (the first pose's)."""
        radii = self.hands[side].hand.collision.radii  # (5, 4)
        k = len(poses)
        return (
            np.concatenate([p.reshape(-1, 2, 3) for p in poses]),
            np.tile(radii.reshape(-1), k),
            np.repeat(np.arange(N_FINGERS * k), radii.shape[1]),
            np.arange(radii.size * k) < radii.size,
        )

    def hands_clearance(self, q: np.ndarray) -> np.ndarray:
        """Smallest clearance [m] between the two hands of (B, n) poses [rad], (B,): each
        hand's phalanges against the other's phalanges, palm box and arm capsules, as the arm
        QP's :class:`~robostar_retarget.two_hand.TwoHandLimit` checks them (``inf``: nothing
        within its detection distance, or no such check: one hand, or its config off)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        th = self.arm.two_hand
        out = np.full(len(q), np.inf)
        if th is None or len(self.hands) < 2:
            return out
        if self._clearance is None:  # a limit of its own: the QP's keeps its hands and start
            self._clearance = (
                TwoHandLimit(
                    self.arm.model,
                    n_parts=N_FINGERS,
                    sweep=False,
                    approach_gain=1.0,
                    minimum_distance=th.minimum_distance,
                    detection_distance=th.detection_distance,
                ),
                mujoco.MjData(self.arm.model),
            )
        limit, data = self._clearance
        seg = self._hand_segments(q)
        for b in range(len(q)):
            for side in self.hands:
                limit.set_hand(side, *self._capsules(side, [seg[side][b]]))
            data.qpos[:] = self.arm._qpos(q[b, self.arm.spec_index])
            mujoco.mj_kinematics(self.arm.model, data)
            out[b] = float(limit.closest(data)[0].min())
        return out

    def _separate_hands(self, q: np.ndarray, prev: np.ndarray, step: np.ndarray) -> np.ndarray:
        """(B, n) output poses whose hands the output stage moved into self-collision ->
        separated again, each joint within ``step`` of ``prev`` ((B, n) or (n,)) [rad]."""
        q = q.copy()
        for side, solver in self.hands.items():
            idx = self.hand_index[side]
            p = np.asarray(prev)[..., idx]
            lo, hi = p - step[idx], p + step[idx]
            q[:, idx] = solver.separate(q[:, idx], lower=lo, upper=hi)
            if q.shape[0] == 1 and np.ndim(p) == 1:  # one output frame: keep its path clear
                q[0, idx] = solver.plan_step(p, q[0, idx], lower=lo, upper=hi)
        return q


def _envelope_bound(hand: HandModel, samples: int = 4000) -> float:
    """The largest half-diagonal [m] of the hand envelopes (finger box, thumb box) over a
    seeded sample of ``hand``'s joint ranges and its corners, with 10 % to spare."""
    rng = np.random.default_rng(0)
    q = np.concatenate(
        [rng.uniform(hand.lower, hand.upper, (samples, hand.lower.size)), [hand.lower, hand.upper]]
    )
    seg = segments(hand.forward(q))  # (S, 5, 4, 2, 3)
    r = float(hand.collision.radii.max())
    diag = []
    for pts in (seg[:, 1:, 1:], seg[:, 0, 1:]):
        pts = pts.reshape(len(q), -1, 3)
        half = 0.5 * (pts.max(axis=1) - pts.min(axis=1)) + r
        diag.append(np.linalg.norm(half, axis=-1).max())
    return 1.1 * float(max(diag))


def _is_mirror(left: HandModel, right: HandModel) -> bool:
    """True when ``left`` is ``right`` reflected through its palm's y = 0 plane."""
    q = np.random.default_rng(0).uniform(right.lower, right.upper, (4, 20))
    pl, pr = left.forward(q)["points"], right.forward(q)["points"]
    return bool(
        np.allclose(pl, pr * np.array([1.0, -1.0, 1.0]), atol=1e-9)
        and np.array_equal(left.lower, right.lower)
        and np.array_equal(left.upper, right.upper)
    )

"""Hand retargeting: palm-normalised human finger geometry -> 20 Wuji-style hand joints.

DexPilot-style vector retargeting, solved as a bounded Levenberg-Marquardt least squares
(vectorised over frames). All quantities are in the robot **palm frame** (+z distal, +x
palmar, +y radial on the right hand / ulnar on the left) [m].

Targets per finger f (1 thumb ... 5 pinky), from the 21 human keypoints (wrist, then per
finger joints 1-3 and tip), by per-phalanx direction-preserving scaling anchored at the
robot's fixed finger base ``A_f`` (link1 origin):
``X3 = A + L13 u(h2 - h1)``, ``X4 = X3 + L34 u(h3 - h2)``, ``X5 = X4 + L45 u(tip - h3)``,
with robot phalanx lengths L and unit directions u of the human phalanges. The robot points
matched to them are the link3 origin (PIP; thumb MCP), link4 origin (DIP; thumb IP) and the
fingertip site. DexPilot's inter-finger vectors add the thumb-tip-to-fingertip vectors,
scaled by the hand-size ratio and weighted up when the human pinch distance is small.
A temporal term pulls toward the previous solution and a tiny one toward the neutral pose.
One hinge residual per checked capsule pair (:mod:`hand_collision`) keeps the phalanges of
the hand apart from each other and from the palm.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from typing import Final

import mujoco
import numpy as np

from robostar_retarget import hand_kernel
from robostar_retarget.errors import ConfigError, RobotModelError, TargetShapeError
from robostar_retarget.hand_collision import HandCollisionModel, segments
from robostar_retarget.robot import N_FINGER_JOINTS, N_FINGERS, RobotSpec, Side, hand_joint_names

N_KEYPOINTS: Final = 21
# (3 points, 1, 4 joints): link3 origin depends on joints 1-2, link4 origin on 1-3, tip on 1-4
_JAC_MASK: Final = np.array([[k < m + 2 for k in range(4)] for m in range(3)], float)[:, None, :]


@dataclass(frozen=True)
class HandRetargetConfig:
    """Weights of the hand objective (dimensionless unless stated).

    Attributes:
        position_weight: weight of the PIP/DIP/tip point residuals [1/m] (100: 1 cm costs
            like 1 rad of the regularisers below).
        tip_weight: extra factor on the fingertip residuals.
        pinch_weight: base weight of the thumb-tip-to-fingertip vectors [1/m].
        pinch_boost: added weight when the human pinch distance is ~0 [1/m].
        pinch_distance: distance scale of the boost [m].
        temporal_weight: pull toward the previous solution [1/rad].
        neutral_weight: pull toward the neutral pose (0 clipped into range) [1/rad].
        damping: Levenberg-Marquardt damping.
        iterations: most Levenberg-Marquardt iterations per frame and solve (warm started).
        tolerance: a frame stops iterating once a step lowers its objective by less than
            this fraction (most frames stop after a few iterations).
        thumb_starts: extra thumb joint1-4 starts [rad] for whole sequences
            (:meth:`HandRetargeter.solve_sequence`): the thumb's four oblique joints make
            the objective multi-modal, so each frame is solved from the geometric guess and
            from these, and a dynamic programme picks one branch per frame.
        branch_weight: weight of the squared joint change between consecutive frames in
            that programme [1/rad^2]; higher values switch branches less often.
        collision_weight: weight of the self-collision hinge residuals [1/m]
            (:mod:`hand_collision`: phalanx capsules against other fingers and the palm);
            0 turns self-collision avoidance off.
        collision_margin: clearance the hinge keeps between the checked surfaces [m].
        separation_weight: weight of the squared joint change when a pose that the output
            stage (smoothing, velocity limits) moved into self-collision is separated again
            (:meth:`HandRetargeter.separate`) [1/rad^2].
        sweep_samples: interior points at which the straight joint-space path between two
            consecutive output poses (what a follower plays between two references) is
            checked for self-collision (:meth:`HandRetargeter.path_clearance`); 0 turns the
            check and the planning around (:meth:`HandRetargeter.plan_step`) off.
        sweep_depth: a path counts as cutting through where it goes deeper than this into
            the hand [m] (shallower passes are left to the finger's compliance).
        route_samples: random waypoints (besides the structured ones) of a route around.
        route_seed: seed of those waypoints (a route is reproducible).
        compiled: use the numba kernel (:mod:`hand_kernel`) when numba is installed (same
            result as the numpy path, about 10x faster); False forces numpy.
    """

    position_weight: float = 100.0
    tip_weight: float = 1.5
    pinch_weight: float = 30.0
    pinch_boost: float = 200.0
    pinch_distance: float = 0.02
    temporal_weight: float = 0.05
    neutral_weight: float = 0.002
    damping: float = 1e-4
    iterations: int = 20
    tolerance: float = 1e-3
    thumb_starts: tuple[tuple[float, float, float, float], ...] = ((0.8, 0.4, 0.5, 0.3),)
    branch_weight: float = 30.0
    collision_weight: float = 1000.0
    collision_margin: float = 0.002
    separation_weight: float = 1.0
    sweep_samples: int = 3
    sweep_depth: float = 0.003
    route_samples: int = 12
    route_seed: int = 0
    compiled: bool = True


class HandModel:
    """Numpy forward kinematics of one 5 x 4-joint hand in its palm frame.

    Read from a MuJoCo model by name (``{side}_finger{f}_link{k}`` bodies, their joints and
    ``{side}_finger{f}_tip`` sites), so it reproduces ``mj_kinematics`` exactly;
    ``collision`` is the hand's :class:`HandCollisionModel` read from the same model.
    """

    def __init__(self, model: mujoco.MjModel, spec: RobotSpec, side: Side) -> None:
        if not spec.has_hand(side):
            raise RobotModelError(f"robot has no 20-DoF hand on the {side} side")
        self.side = side
        self.joint_names = hand_joint_names(side)
        idx = spec.group_indices(f"{side}_hand")
        self.lower = spec.lower[idx].copy()  # (20,)
        self.upper = spec.upper[idx].copy()
        pos = np.empty((N_FINGERS, N_FINGER_JOINTS, 3))
        rot = np.empty((N_FINGERS, N_FINGER_JOINTS, 3, 3))
        axis = np.empty((N_FINGERS, N_FINGER_JOINTS, 3))
        tip = np.empty((N_FINGERS, 3))
        palm = None
        for f in range(N_FINGERS):
            for k in range(N_FINGER_JOINTS):
                b = mujoco.mj_name2id(
                    model, mujoco.mjtObj.mjOBJ_BODY, f"{side}_finger{f + 1}_link{k + 1}"
                )
                j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, self.joint_names[4 * f + k])
                if b < 0 or j < 0 or model.jnt_bodyid[j] != b:
                    raise RobotModelError(
                        f"hand {side}: body {side}_finger{f + 1}_link{k + 1} with its joint "
                        f"{self.joint_names[4 * f + k]} not found"
                    )
                if np.linalg.norm(model.jnt_pos[j]) > 1e-9:
                    raise RobotModelError(
                        f"joint {self.joint_names[4 * f + k]} is not at its body origin"
                    )
                if k == 0:
                    parent = int(model.body_parentid[b])
                    if palm is None:
                        palm = parent
                    elif parent != palm:
                        raise RobotModelError(f"hand {side}: fingers hang off different bodies")
                pos[f, k] = model.body_pos[b]
                mat = np.empty(9)
                mujoco.mju_quat2Mat(mat, model.body_quat[b])
                rot[f, k] = mat.reshape(3, 3)
                axis[f, k] = model.jnt_axis[j]
            s = mujoco.mj_name2id(
                model, mujoco.mjtObj.mjOBJ_SITE, spec.sites[f"{side}_finger{f + 1}_tip"]
            )
            if model.site_bodyid[s] != b:
                raise RobotModelError(f"tip site of finger {f + 1} ({side}) is not on link4")
            tip[f] = model.site_pos[s]
        self.palm_body = int(palm)
        self._pos, self._rot, self._axis, self._tip = pos, rot, axis, tip
        # skew matrices of the local axes for Rodrigues, (5, 4, 3, 3)
        a = axis
        K = np.zeros((N_FINGERS, N_FINGER_JOINTS, 3, 3))
        K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -a[..., 2], a[..., 1], -a[..., 0]
        K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = a[..., 2], -a[..., 1], a[..., 0]
        self._K, self._K2 = K, K @ K
        self.neutral = np.clip(0.0, self.lower, self.upper)
        zero = self.forward(np.zeros((1, N_FINGERS * N_FINGER_JOINTS)))
        self.rest_direction = _unit(zero["points"][0, :, 1] - zero["points"][0, :, 0])  # (5, 3)
        self.rest_axes = zero["axes"][0]  # (5, 4, 3) joint axes at q = 0
        rest = self.forward(self.neutral[None])
        self.base = rest["points"][0, :, 0].copy()  # (5, 3) fixed finger bases A_f
        p = rest["points"][0]
        self.lengths = np.linalg.norm(np.diff(p, axis=1), axis=-1)  # (5, 3): A-P3, P3-P4, P4-tip
        self.collision = HandCollisionModel.from_model(model, self)

    def forward(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """FK of (B, 20) joint angles [rad] in the palm frame.

        Returns a dict with ``points`` (B, 5, 4, 3): per finger the base (link1 origin), link3
        origin, link4 origin, fingertip [m]; ``origins`` (B, 5, 4, 3) joint origins;
        ``axes`` (B, 5, 4, 3) joint axes (unit, palm frame).
        """
        q = np.asarray(q, dtype=float).reshape(-1, N_FINGERS, N_FINGER_JOINTS)
        B = q.shape[0]
        if hand_kernel.AVAILABLE:  # compiled, the same chain (tests compare both)
            shape = (B, N_FINGERS, N_FINGER_JOINTS, 3)
            points, origins, axes = np.empty(shape), np.empty(shape), np.empty(shape)
            hand_kernel.forward(
                np.ascontiguousarray(q), self._pos, self._rot, self._axis, self._tip,
                points, origins, axes,
            )  # fmt: skip
            return {"points": points, "origins": origins, "axes": axes}
        return self._forward_numpy(q)

    def _forward_numpy(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`forward` in numpy, (B, 5, 4) joint angles."""
        B = q.shape[0]
        s, c = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
        Rq = np.eye(3) + s * self._K + (1.0 - c) * self._K2  # (B, 5, 4, 3, 3)
        R = np.broadcast_to(np.eye(3), (B, N_FINGERS, 3, 3))
        o = np.zeros((B, N_FINGERS, 3))
        origins = np.empty((B, N_FINGERS, N_FINGER_JOINTS, 3))
        axes = np.empty((B, N_FINGERS, N_FINGER_JOINTS, 3))
        for k in range(N_FINGER_JOINTS):
            o = o + (R @ self._pos[:, k, :, None])[..., 0]
            Rb = R @ self._rot[:, k]  # (B, 5, 3, 3) body frame before the joint turns
            origins[:, :, k] = o
            axes[:, :, k] = (Rb @ self._axis[:, k, :, None])[..., 0]
            R = Rb @ Rq[:, :, k]
        tip = o + (R @ self._tip[:, :, None])[..., 0]
        points = np.stack([origins[:, :, 0], origins[:, :, 2], origins[:, :, 3], tip], axis=2)
        return {"points": points, "origins": origins, "axes": axes}


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def _signed_angle(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Angle from unit vectors ``a`` to ``b`` about ``axis`` [rad] (broadcasting, last dim 3)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    triple = (a1 * b2 - a2 * b1) * axis[..., 0] + (a2 * b0 - a0 * b2) * axis[..., 1]
    triple = triple + (a0 * b1 - a1 * b0) * axis[..., 2]  # (a x b) . axis, as np.cross would
    return np.arctan2(triple, a0 * b0 + a1 * b1 + a2 * b2)


def human_phalanx_directions(hand_kp: np.ndarray) -> np.ndarray:
    """(B, 21, 3) palm-normalised human keypoints -> (B, 5, 3, 3) unit phalanx directions."""
    kp = hand_kp[:, 1:].reshape(-1, N_FINGERS, 4, 3)  # (B, 5, [j1, j2, j3, tip], 3)
    d = np.diff(kp, axis=2)
    return d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)


class HandRetargeter:
    """Bounded Gauss-Newton vector retargeting for one hand (see the module docstring)."""

    def __init__(self, hand: HandModel, config: HandRetargetConfig | None = None) -> None:
        self.hand = hand
        self.config = config or HandRetargetConfig()
        self._separator: HandRetargeter | None = None  # hinges only (:meth:`separate`)

    def keypoint_targets(self, hand_kp: np.ndarray) -> dict[str, np.ndarray]:
        """Robot-space targets for (B, 21, 3) palm-normalised human keypoints.

        Returns ``points`` (B, 5, 3, 3): targets of link3 origin, link4 origin, tip per finger
        [m]; ``pinch`` (B, 4, 3): thumb-tip-to-fingertip vectors (fingers 2-5) scaled to the
        robot hand; ``pinch_distance`` (B, 4) the human pinch distances [m].
        """
        hand_kp = np.asarray(hand_kp, dtype=float)
        if hand_kp.ndim != 3 or hand_kp.shape[1:] != (N_KEYPOINTS, 3):
            raise TargetShapeError(
                f"hand keypoints must have shape (B, 21, 3), got {hand_kp.shape}"
            )
        u = human_phalanx_directions(hand_kp)  # (B, 5, 3, 3)
        steps = u * self.hand.lengths[None, :, :, None]
        points = self.hand.base[None, :, None, :] + np.cumsum(steps, axis=2)
        kp = hand_kp[:, 1:].reshape(-1, N_FINGERS, 4, 3)
        human_len = np.linalg.norm(np.diff(kp[:, 2], axis=1), axis=-1).sum(-1)  # middle finger
        scale = self.hand.lengths[2].sum() / np.maximum(human_len, 1e-6)  # (B,)
        h_pinch = kp[:, 1:, 3] - kp[:, :1, 3]  # (B, 4, 3)
        pinch = h_pinch * scale[:, None, None]
        if self.config.collision_weight > 0:
            # touching tips: the capsule ends meet, their centres 2 radii + the margin apart
            radii = self.hand.collision.radii[:, 3]  # the distal capsules
            touch = (radii[0] + radii[1:] + self.config.collision_margin)[None, :, None]
            norm = np.linalg.norm(pinch, axis=-1, keepdims=True)
            pinch = pinch * np.maximum(1.0, touch / np.maximum(norm, 1e-9))
        return {
            "points": points,
            "pinch": pinch,
            "pinch_distance": np.linalg.norm(h_pinch, axis=-1),
        }

    def initial_guess(self, hand_kp: np.ndarray) -> np.ndarray:
        """(B, 21, 3) keypoints -> (B, 20) geometric initial angles [rad] (clipped).

        Fingers 2-5: joint1 = signed angle of the human proximal phalanx from the robot's
        rest finger direction about the rest joint1 axis, joint3/joint4 = signed angles
        between consecutive human phalanges about the rest joint3/joint4 axes, joint2 = 0.
        The thumb starts at the neutral pose.
        """
        u = human_phalanx_directions(np.asarray(hand_kp, dtype=float))  # (B, 5, 3, 3)
        ax = self.hand.rest_axes
        q = np.broadcast_to(self.hand.neutral, (u.shape[0], 20)).copy().reshape(-1, 5, 4)
        q[:, 1:, 0] = _signed_angle(self.hand.rest_direction[1:], u[:, 1:, 0], ax[1:, 0])
        q[:, 1:, 1] = 0.0
        q[:, 1:, 2] = _signed_angle(u[:, 1:, 0], u[:, 1:, 1], ax[1:, 2])
        q[:, 1:, 3] = _signed_angle(u[:, 1:, 1], u[:, 1:, 2], ax[1:, 3])
        return np.clip(q.reshape(-1, 20), self.hand.lower, self.hand.upper)

    def solve(
        self,
        hand_kp: np.ndarray,
        *,
        q_init: np.ndarray | None = None,
        q_prev: np.ndarray | None = None,
        select: str = "iterate",
    ) -> tuple[np.ndarray, np.ndarray]:
        """Retarget B frames at once.

        Args:
            hand_kp: (B, 21, 3) palm-normalised human keypoints [m] (robot palm axes).
            q_init: (B, 20) or (20,) warm start [rad] (default: :meth:`initial_guess`).
            q_prev: (B, 20) or (20,) previous solution for the temporal term (default: none).
                When given, both ``q_init`` (or the geometric guess) and ``q_prev`` are tried
                as starts and, per frame, the one with the lower objective is kept: this
                avoids flips between the PIP/DIP solution branches over time.
            select: with two starts, ``"iterate"`` runs Gauss-Newton from both and keeps the
                better result; ``"evaluate"`` (half the cost, for streaming) keeps the start
                with the lower initial objective and iterates from it only.
        Returns:
            q: (B, 20) joint angles within limits [rad]; tip_error: (B, 5) fingertip distance
            to its palm-normalised target [m].
        """
        tgt = self.keypoint_targets(hand_kp)
        B = tgt["points"].shape[0]
        prev = None if q_prev is None else np.broadcast_to(q_prev, (B, 20))
        first = self.initial_guess(hand_kp) if q_init is None else q_init
        starts = [np.broadcast_to(first, (B, 20))] + ([] if prev is None else [prev])
        if select not in ("iterate", "evaluate"):
            raise ConfigError(f"select must be 'iterate' or 'evaluate', got {select!r}")
        if select == "evaluate" and len(starts) > 1:
            lo, hi = self.hand.lower, self.hand.upper
            both = {k: np.concatenate([v, v]) for k, v in tgt.items()}  # both starts, one call
            c = self._gauss_newton(
                both, np.clip(np.concatenate(starts), lo, hi), np.concatenate([prev, prev]),
                iterations=0,
            )[1]  # fmt: skip
            starts = [np.where((c[B:] < c[:B])[:, None], starts[1], starts[0])]
        best_q, best_cost = None, None
        for start in starts:
            q, cost = self._gauss_newton(
                tgt, np.clip(start, self.hand.lower, self.hand.upper), prev
            )
            if best_q is None:
                best_q, best_cost = q, cost
            else:
                better = cost < best_cost
                best_q = np.where(better[:, None], q, best_q)
                best_cost = np.where(better, cost, best_cost)
        fk = self.hand.forward(best_q)
        tip_err = np.linalg.norm(fk["points"][:, :, 3] - tgt["points"][:, :, 2], axis=-1)
        return best_q, tip_err

    def candidates(self, hand_kp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-frame solutions from the geometric guess and each of ``thumb_starts``.

        Args:
            hand_kp: (B, 21, 3) palm-normalised keypoints [m].
        Returns:
            q (K, B, 20) [rad], objective (K, B), tip_error (K, B, 5) [m].
        """
        tgt = self.keypoint_targets(hand_kp)
        guess = self.initial_guess(hand_kp)
        qs, costs, errs = [], [], []
        for thumb in (None, *self.config.thumb_starts):
            start = guess.copy()
            if thumb is not None:
                start[:, :N_FINGER_JOINTS] = thumb
            start = np.clip(start, self.hand.lower, self.hand.upper)
            q, cost = self._gauss_newton(tgt, start, None)
            tips = self.hand.forward(q)["points"][:, :, 3]
            qs.append(q)
            costs.append(cost)
            errs.append(np.linalg.norm(tips - tgt["points"][:, :, 2], axis=-1))
        return np.stack(qs), np.stack(costs), np.stack(errs)

    def solve_sequence(
        self, hand_kp: np.ndarray, *, q_start: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Retarget a (T, 21, 3) keypoint sequence with temporally consistent branches.

        Returns q (T, 20) [rad] and tip_error (T, 5) [m]; ``q_start`` (20,) is the pose
        before the first frame (its distance enters the first transition).
        """
        Q, C, E = self.candidates(hand_kp)
        k = select_branches(Q, C, self.config.branch_weight, q_start=q_start)
        t = np.arange(Q.shape[1])
        return Q[k, t], E[k, t]

    def _residual(self, tgt, q, prev, *, jacobian: bool):
        cfg = self.config
        B = q.shape[0]
        fk = self.hand.forward(q)
        w_pts = cfg.position_weight * np.array([1.0, 1.0, cfg.tip_weight])  # (3,)
        w_pinch = cfg.pinch_weight + cfg.pinch_boost * np.exp(
            -((tgt["pinch_distance"] / cfg.pinch_distance) ** 2)
        )  # (B, 4)
        P = fk["points"][:, :, 1:]  # (B, 5, 3, 3)
        tips = fk["points"][:, :, 3]  # (B, 5, 3)
        r_pts = (P - tgt["points"]) * w_pts[None, None, :, None]
        r_pinch = (tips[:, 1:] - tips[:, :1] - tgt["pinch"]) * w_pinch[..., None]
        parts = [r_pts.reshape(B, -1), r_pinch.reshape(B, -1)]
        use_col = cfg.collision_weight > 0 and self.hand.collision.n_rows > 0
        if use_col:
            col = self.hand.collision
            pair_c, palm_c, pair_geo, palm_geo = col.evaluate(segments(fk))
            clearance = np.concatenate([pair_c, palm_c], axis=1)  # (B, P + Q)
            active = clearance < cfg.collision_margin
            parts.append(
                np.where(active, cfg.collision_weight * (cfg.collision_margin - clearance), 0.0)
            )
        r = np.concatenate(parts, axis=1)
        cost = np.sum(r * r, axis=1) + cfg.neutral_weight * np.sum(
            (q - self.hand.neutral) ** 2, axis=1
        )
        if prev is not None:
            cost = cost + cfg.temporal_weight * np.sum((q - prev) ** 2, axis=1)
        if not jacobian:
            return r, None, cost
        J_all = self._point_jacobians(fk)  # (B, 5, 3, 3, 20)
        J_pts = J_all * w_pts[None, None, :, None, None]
        J_tip = J_all[:, :, 2]  # (B, 5, 3, 20)
        J_pinch = (J_tip[:, 1:] - J_tip[:, :1]) * w_pinch[..., None, None]
        J_parts = [J_pts.reshape(B, -1, 20), J_pinch.reshape(B, -1, 20)]
        if use_col:
            dc = self._clearance_jacobian(fk, pair_geo, palm_geo)  # (B, P + Q, 20)
            J_parts.append(np.where(active[..., None], -cfg.collision_weight * dc, 0.0))
        J = np.concatenate(J_parts, axis=1)
        return r, J, cost

    def _clearance_jacobian(self, fk, pair_geo, palm_geo) -> np.ndarray:
        """(B, P + Q, 20): d(clearance)/dq of every pair and palm point (module docstring of
        :mod:`hand_collision`): the normal times the closest points' Jacobian difference."""
        col = self.hand.collision
        o, ax = fk["origins"], fk["axes"]  # (B, 5, 4, 3)
        pa, pb, n = pair_geo
        pp, n_palm = palm_geo
        P, Q = len(col.pairs), len(col.palm_points)
        B = o.shape[0]
        dc = np.zeros((B, P + Q, 20))
        f, i, g, j = col.pairs.T
        fp, ip = col.palm_points.T
        rows_p, rows_q = np.arange(P), P + np.arange(Q)
        for k in range(N_FINGER_JOINTS):
            va = np.sum(np.cross(ax[:, f, k], pa - o[:, f, k]) * n, axis=-1) * (k <= i)
            vb = np.sum(np.cross(ax[:, g, k], pb - o[:, g, k]) * n, axis=-1) * (k <= j)
            dc[:, rows_p, 4 * f + k] += va
            dc[:, rows_p, 4 * g + k] -= vb
            vq = np.sum(np.cross(ax[:, fp, k], pp - o[:, fp, k]) * n_palm, axis=-1) * (k <= ip)
            dc[:, rows_q, 4 * fp + k] += vq
        return dc

    def separate(
        self,
        q: np.ndarray,
        *,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
        iterations: int | None = None,
    ) -> np.ndarray:
        """Move (B, 20) hand poses [rad] the least so that no checked pair is closer than
        ``collision_margin`` (:mod:`hand_collision`), within ``lower``/``upper`` ((20,) or
        (B, 20) [rad]; default the joint limits; a caller passes its velocity-limited box).

        The objective is the self-collision hinges plus ``separation_weight`` times the
        squared change [1/rad^2]; poses already clear are returned unchanged. It runs to
        convergence unless ``iterations`` caps the Levenberg-Marquardt steps.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        cfg = self.config
        if cfg.collision_weight <= 0 or self.hand.collision.n_rows == 0:
            return q.copy()
        lo = self.hand.lower if lower is None else np.maximum(lower, self.hand.lower)
        hi = self.hand.upper if upper is None else np.minimum(upper, self.hand.upper)
        hi = np.maximum(hi, lo)
        B = q.shape[0]
        tgt = {
            "points": np.zeros((B, N_FINGERS, 3, 3)),
            "pinch": np.zeros((B, N_FINGERS - 1, 3)),
            "pinch_distance": np.full((B, N_FINGERS - 1), np.inf),
        }
        if self._separator is None:  # the config is frozen: built once
            self._separator = HandRetargeter(
                self.hand,
                replace(
                    cfg,
                    position_weight=0.0,
                    pinch_weight=0.0,
                    pinch_boost=0.0,
                    neutral_weight=0.0,
                    temporal_weight=cfg.separation_weight,
                    # to convergence: at the frame solver's tolerance a separation stopped
                    # with fingers still up to 6 mm inside each other (measured on SynthSign)
                    iterations=max(cfg.iterations, 50),
                    tolerance=min(cfg.tolerance, 1e-9),
                ),
            )
        start = np.clip(q, lo, hi)
        out, _ = self._separator._gauss_newton(
            tgt, start, q, bounds=(lo, hi), iterations=iterations
        )
        return out

    def clearance(self, q: np.ndarray) -> np.ndarray:
        """Smallest self-collision clearance [m] of (B, 20) poses [rad], (B,) (``inf`` when
        no pair is checked)."""
        seg = segments(self.hand.forward(q))
        col = self.hand.collision
        if hand_kernel.AVAILABLE:  # compiled: the same distances, reduced in place
            out = np.empty(seg.shape[0])
            hand_kernel.min_clearance(
                np.ascontiguousarray(seg), col.pairs, col.palm_points, col.palm_s,
                col.palm_center, col.palm_rotation, col.palm_half, col.radii, out,
            )  # fmt: skip
            return out
        pair_c, palm_c = col.clearances(seg)
        return np.minimum(pair_c.min(axis=1, initial=np.inf), palm_c.min(axis=1, initial=np.inf))

    def path_clearance(
        self, q0: np.ndarray, q1: np.ndarray, *, samples: int | None = None
    ) -> np.ndarray:
        """Smallest self-collision clearance [m] on (B, 20) straight joint-space paths from
        ``q0`` to ``q1`` [rad], at ``samples`` (default ``sweep_samples``) evenly spaced
        interior points, (B,); ``inf`` with no interior point or no checked pair."""
        q0, q1 = np.atleast_2d(q0), np.atleast_2d(q1)
        B = max(q0.shape[0], q1.shape[0])
        S = self.config.sweep_samples if samples is None else samples
        if S <= 0 or self.hand.collision.n_rows == 0:
            return np.full(B, np.inf)
        s = np.arange(1, S + 1) / (S + 1)
        q = (q0[:, None] + s[None, :, None] * (q1 - q0)[:, None]).reshape(-1, 20)
        return self.clearance(q).reshape(B, S).min(axis=1)

    def plan_step(
        self,
        prev: np.ndarray,
        q: np.ndarray,
        *,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> np.ndarray:
        """The next output pose from ``prev`` (20,) toward ``q`` (20,) [rad] that does not
        cut through the hand on the way.

        Two clear consecutive poses can still have a finger pass through another between
        them (a thumb crossing the fingertips while the fingers curl, at the thumb's speed
        limit): a follower, and the real hand, would jam there. Where the straight path goes
        deeper than ``sweep_depth`` into the hand (:meth:`path_clearance`; shallower passes
        are left to the fingers' compliance), a route is planned on a small roadmap: the
        two poses, the combinations of the thumb and of the fingers at ``prev``, at ``q`` and
        straight (neutral), and ``route_samples`` random poses near the midpoint pushed clear
        (:meth:`separate`); edges are the clear straight paths (checked at twice the
        ``sweep_samples``), the shortest route in joint distance wins. The pose returned lies
        on the route's first edge, as far as ``lower``/``upper`` (the caller's velocity box,
        default the joint limits) allow; the next call plans again from there. With no route,
        or where ``prev`` itself is not clear, ``q`` is returned (nothing better is known).
        """
        prev = np.asarray(prev, dtype=float).reshape(20)
        q = np.asarray(q, dtype=float).reshape(20)
        depth = self.config.sweep_depth
        if self.config.sweep_samples <= 0 or self.path_clearance(prev, q)[0] >= -depth:
            return q.copy()
        margin = self.config.collision_margin
        if self.clearance(prev[None])[0] < 0.5 * margin:
            return q.copy()
        thumb = slice(0, N_FINGER_JOINTS)
        fingers = slice(N_FINGER_JOINTS, 20)
        nodes = [prev, q]
        for t_src in (prev, q, self.hand.neutral):
            for f_src in (prev, q, self.hand.neutral):
                v = np.empty(20)
                v[thumb], v[fingers] = t_src[thumb], f_src[fingers]
                nodes.append(v)
        rng = np.random.default_rng(self.config.route_seed)
        mid = 0.5 * (prev + q)
        spread = 0.5 * np.abs(q - prev) + 0.1
        if self.config.route_samples > 0:
            near = mid + rng.normal(size=(self.config.route_samples, 20)) * spread
            near = np.clip(near, self.hand.lower, self.hand.upper)
            nodes += list(self.separate(near, iterations=5))  # roughly: unclear ones dropped
        V = np.clip(np.stack(nodes), self.hand.lower, self.hand.upper)
        ok = self.clearance(V) >= 0.5 * margin
        ok[:2] = True
        V = V[ok]
        route = self._route(V, samples=2 * self.config.sweep_samples)
        if route is None:
            return q.copy()
        first = route[1]
        d = V[first] - prev
        lo = self.hand.lower if lower is None else np.maximum(lower, self.hand.lower)
        hi = self.hand.upper if upper is None else np.minimum(upper, self.hand.upper)
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(d > 0, (hi - prev) / d, np.where(d < 0, (lo - prev) / d, np.inf))
        s = float(np.clip(room.min(initial=1.0), 0.0, 1.0))
        return prev + s * d

    def _route(self, V: np.ndarray, *, samples: int) -> list[int] | None:
        """Shortest route (node indices) from node 0 to node 1 of the roadmap ``V`` (N, 20)
        whose straight edges are clear; lazily: the shortest route in joint distance is
        found, its unchecked edges checked in order, a blocked edge removed and the search
        repeated (edges are checked only where a route needs them). None: no route."""
        N = len(V)
        W = np.linalg.norm(V[:, None] - V[None], axis=-1)
        np.fill_diagonal(W, np.inf)
        checked = np.zeros((N, N), bool)
        while True:
            dist, back, done = np.full(N, np.inf), np.full(N, -1), np.zeros(N, bool)
            dist[0] = 0.0
            while True:  # Dijkstra on the dense graph
                u = int(np.argmin(np.where(done, np.inf, dist)))
                if done[u] or not np.isfinite(dist[u]) or u == 1:
                    break
                done[u] = True
                alt = dist[u] + W[u]
                better = alt < dist
                dist[better], back[better] = alt[better], u
            if not np.isfinite(dist[1]):
                return None
            route = [1]
            while route[-1] != 0:
                route.append(int(back[route[-1]]))
            route.reverse()
            blocked = False
            for u, v in itertools.pairwise(route):
                if checked[u, v]:
                    continue
                checked[u, v] = checked[v, u] = True
                if self.path_clearance(V[u], V[v], samples=samples)[0] < 0.0:
                    W[u, v] = W[v, u] = np.inf
                    blocked = True
                    break
            if not blocked:
                return route

    def _gauss_newton(self, tgt, q, prev, *, iterations: int | None = None, bounds=None):
        """Bounded damped Gauss-Newton from (B, 20) ``q``; returns (q, objective (B,)).

        ``bounds``: (lower, upper), each (20,) or (B, 20) [rad]; default the joint limits.
        """
        cfg = self.config
        n_iter = max(0, cfg.iterations if iterations is None else iterations)
        B = q.shape[0]
        lo, hi = (self.hand.lower, self.hand.upper) if bounds is None else bounds
        lo = np.ascontiguousarray(np.broadcast_to(lo, (B, 20)), dtype=float)
        hi = np.ascontiguousarray(np.broadcast_to(hi, (B, 20)), dtype=float)
        if cfg.compiled and hand_kernel.AVAILABLE:
            hm = self.hand
            col = hm.collision
            w_pts = cfg.position_weight * np.array([1.0, 1.0, cfg.tip_weight])
            w_pinch = cfg.pinch_weight + cfg.pinch_boost * np.exp(
                -((tgt["pinch_distance"] / cfg.pinch_distance) ** 2)
            )
            q = np.ascontiguousarray(q, dtype=float)
            return hand_kernel.gauss_newton(
                np.ascontiguousarray(tgt["points"]),
                np.ascontiguousarray(tgt["pinch"]),
                np.ascontiguousarray(w_pinch),
                q,
                q if prev is None else np.ascontiguousarray(prev, dtype=float),
                prev is not None,
                hm._pos, hm._rot, hm._axis, hm._tip,
                lo, hi, hm.neutral, w_pts,
                float(cfg.neutral_weight), float(cfg.temporal_weight), float(cfg.damping),
                n_iter,
                float(cfg.tolerance),
                col.pairs, col.palm_points, col.palm_s,
                col.palm_center, col.palm_rotation, col.palm_half,
                col.radii, float(cfg.collision_margin), float(cfg.collision_weight),
            )  # fmt: skip
        eye = np.eye(20)
        reg = cfg.neutral_weight + (0.0 if prev is None else cfg.temporal_weight)
        q_acc, cost_acc = q.copy(), np.full(B, np.inf)
        lam = np.full(B, cfg.damping)
        H_acc, g_acc = np.zeros((B, 20, 20)), np.zeros((B, 20))
        running = np.ones(B, bool)
        for it in range(n_iter + 1):
            # Levenberg-Marquardt: a step is kept only where it lowers the objective; a frame
            # stops when its step gains less than the tolerance or no step helps
            r, J, cost = self._residual(tgt, q, prev, jacobian=True)
            accepted = running & (cost <= cost_acc)
            gain = cost_acc - cost
            if it > 0:
                lam = np.where(
                    running, np.where(accepted, np.maximum(cfg.damping, 0.5 * lam), 10.0 * lam), lam
                )
                stop = (accepted & (gain <= cfg.tolerance * cost)) | (
                    running & ~accepted & (lam > hand_kernel.MAX_DAMPING)
                )
            else:
                stop = np.zeros(B, bool)
            q_acc = np.where(accepted[:, None], q, q_acc)
            cost_acc = np.where(accepted, cost, cost_acc)
            running = running & ~stop
            if it == n_iter or not running.any():
                break
            Jt = J.transpose(0, 2, 1)
            g = (Jt @ r[..., None])[..., 0] + cfg.neutral_weight * (q - self.hand.neutral)
            if prev is not None:
                g = g + cfg.temporal_weight * (q - prev)
            H_acc = np.where(accepted[:, None, None], Jt @ J + reg * eye, H_acc)
            g_acc = np.where(accepted[:, None], g, g_acc)
            step = np.linalg.solve(H_acc + lam[:, None, None] * eye, g_acc[..., None])[..., 0]
            q = np.where(running[:, None], np.clip(q_acc - step, lo, hi), q_acc)
        return q_acc, cost_acc

    def _point_jacobians(self, fk: dict[str, np.ndarray]) -> np.ndarray:
        """(B, 5, 3, 3, 20): d(point)/dq for link3 origin, link4 origin and tip of each finger."""
        P = fk["points"][:, :, 1:]  # (B, 5, 3, 3)
        o, a = fk["origins"], fk["axes"]  # (B, 5, 4, 3)
        B = P.shape[0]
        J = np.zeros((B, N_FINGERS, 3, 3, N_FINGERS, N_FINGER_JOINTS))
        # point m (0: link3 origin, 1: link4 origin, 2: tip) depends on joints k < m + 2
        a_ = a[:, :, None, :, :]  # (B, 5, 1, 4, 3)
        d = P[:, :, :, None, :] - o[:, :, None, :, :]  # (B, 5, 3pts, 4 joints, 3)
        cross = np.stack(
            [
                a_[..., 1] * d[..., 2] - a_[..., 2] * d[..., 1],
                a_[..., 2] * d[..., 0] - a_[..., 0] * d[..., 2],
                a_[..., 0] * d[..., 1] - a_[..., 1] * d[..., 0],
            ],
            axis=-2,
        )  # (B, 5, 3pts, 3 xyz, 4 joints)
        cross *= _JAC_MASK  # point m depends on joints k < m + 2
        f = np.arange(N_FINGERS)
        J[:, f, :, :, f, :] = cross.transpose(1, 0, 2, 3, 4)  # block diagonal per finger
        return J.reshape(B, N_FINGERS, 3, 3, N_FINGERS * N_FINGER_JOINTS)


def select_branches(
    q: np.ndarray, cost: np.ndarray, weight: float, *, q_start: np.ndarray | None = None
) -> np.ndarray:
    """Viterbi choice of one candidate per frame.

    Minimises ``sum_t cost[k_t, t] + weight * ||q[k_t, t] - q[k_{t-1}, t-1]||^2`` over the
    candidate index sequence ``k`` (dynamic programming, O(T K^2)).

    Args:
        q: (K, T, n) candidate joint vectors; cost: (K, T) their per-frame objective.
        weight: transition weight [1/rad^2].
        q_start: optional (n,) pose before frame 0.
    Returns:
        (T,) chosen candidate index per frame.
    """
    K, T = cost.shape
    acc = cost[:, 0].copy()
    if q_start is not None:
        acc += weight * np.sum((q[:, 0] - q_start) ** 2, axis=-1)
    back = np.zeros((T, K), dtype=int)
    for t in range(1, T):
        trans = weight * np.sum((q[:, t, None] - q[None, :, t - 1]) ** 2, axis=-1)  # (K, K)
        total = acc[None, :] + trans
        back[t] = total.argmin(axis=1)
        acc = total.min(axis=1) + cost[:, t]
    k = np.empty(T, dtype=int)
    k[-1] = int(acc.argmin())
    for t in range(T - 1, 0, -1):
        k[t - 1] = back[t, k[t]]
    return k

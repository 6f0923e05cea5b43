"""Arm (and waist) retargeting: a per-frame task-space QP with ``mink``.

Per frame t it approximately solves (paper eq. robot_retargeting)

    q_t = argmin_{q in Q}  E_task(q; y_t) + l_post E_post(q) + l_temp ||q - q_{t-1}||^2

with ``mink`` FrameTasks on the elbow sites (position) and wrist sites (position and
orientation), a PostureTask toward a nominal signing posture (elbow ambiguity, bimanual
relation), a second PostureTask toward the previous frame's solution (temporal term), and
limits passed **by keyword**: ConfigurationLimit, VelocityLimit and CollisionAvoidanceLimit
between the two hands/forearms and between each of them and the torso/head. The QP is
iterated from the previous solution (warm start) until the step is below a tolerance or an
iteration cap.

The QP runs on a reduced model holding only the waist and arm joints (the hands welded at
q = 0 and represented by coarse IK-only collision proxies, see :func:`arm_ik_model`), so
its size is 17 regardless of the hands. Two deviations from plain mink, both measured on a
hands-crossing motion: the collision bound is applied to the QP displacement (mink 1.3
divides it by dt, see :class:`DisplacementCollisionLimit`), and a per-iteration trust region
(``max_step``) is folded into the velocity-limit box.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mink
import mujoco
import numpy as np

from robostar_retarget.errors import ConfigError, RobotModelError, UnknownSolverError
from robostar_retarget.robot import (
    SIDES,
    WAIST_JOINTS,
    RobotSpec,
    arm_joint_names,
    compile_mjspec,
    load_mjspec,
)
from robostar_retarget.two_hand import TwoHandLimit, cross_rows

# Nominal signing posture [rad]: upper arms slightly forward and out, elbows bent ~70 deg.
DEFAULT_POSTURE = {
    "left_shoulder_pitch_joint": -0.3,
    "left_shoulder_roll_joint": 0.25,
    "left_elbow_joint": 1.2,
    "right_shoulder_pitch_joint": -0.3,
    "right_shoulder_roll_joint": -0.25,
    "right_elbow_joint": 1.2,
}


@dataclass(frozen=True)
class ArmIKConfig:
    """Weights and limits of the arm QP.

    Costs follow mink: a FrameTask cost multiplies the error in [m] (position) or [rad]
    (orientation); a PostureTask cost the joint error [rad].

    Attributes:
        solver: qpsolvers backend name ("daqp", "osqp", "quadprog", ...).
        elbow_position_cost, wrist_position_cost: [1/m].
        wrist_orientation_cost: [1/rad].
        posture_cost: lambda_post of the arm joints, toward ``posture`` (unlisted joints:
            0) [1/rad].
        waist_posture_cost: lambda_post of the waist joints: the 133-D motion has no spine
            motion, so the waist only helps reach and is otherwise held upright [1/rad].
        temporal_cost: lambda_temp, toward the previous frame's solution [1/rad].
        damping: Levenberg-Marquardt damping of the QP.
        max_iterations: QP iterations per frame (cap).
        tolerance: stop when the max joint step of an iteration is below this [rad].
        collision_avoidance: enable the CollisionAvoidanceLimit.
        minimum_distance: collision margin between geoms [m].
        detection_distance: distance below which a geom pair becomes a constraint [m].
        collision_gain: fraction of the remaining gap a QP iteration may close (0-1].
        two_hand_phalanges: between the two hands, check the phalanx capsules and palm boxes
            the hand retargeter gives (:class:`~robostar_retarget.two_hand.TwoHandLimit`,
            via :meth:`ArmIK.set_hand_segments`) instead of the hand envelopes (the boxes
            stay against the other forearm and the torso); False: boxes everywhere.
        two_hand_minimum_distance: clearance kept between the two hands' phalanges and
            palms by those rows [m].
        two_hand_approach_gain: most of the gap between the two hands (above that clearance)
            one frame may close, all QP iterations together: the hands slow down as they
            near each other, so that the robot, which lags its reference, does not run one
            hand into the other (1: only the per-iteration ``collision_gain``).
        two_hand_sweep: the two-hand rows also hold at the middle of the path from the last
            frame (:meth:`TwoHandLimit.set_start`); False: only at the frames.
        near_hands_distance: where the two hands' phalanges start a frame closer than this
            [m], the frame is solved in ``near_hands_iterations`` smaller steps (trust region
            ``near_hands_max_step`` [rad]): the rows are linear in the joints, and a full
            ``max_step`` at the shoulders moves a fingertip off its linear prediction by
            ~``0.6 m * max_step**2 / 2`` (7 mm at 0.15 rad), enough to go through the margin.
        velocity_limit: enable the VelocityLimit (spec velocity limits).
        max_step: trust region of one QP iteration per dof [rad] (folded into the velocity
            limit box); keeps each linearised step small enough for the collision
            constraints, which otherwise tunnel on unreachable or conflicting targets; 0
            disables it.
        posture: nominal joint angles by name [rad].
    """

    solver: str = "daqp"
    elbow_position_cost: float = 0.5
    wrist_position_cost: float = 1.0
    wrist_orientation_cost: float = 0.15
    posture_cost: float = 0.005
    waist_posture_cost: float = 0.2
    temporal_cost: float = 0.005
    damping: float = 1e-3
    max_iterations: int = 3
    tolerance: float = 0.05
    collision_avoidance: bool = True
    minimum_distance: float = 0.01
    detection_distance: float = 0.12
    collision_gain: float = 0.85
    two_hand_phalanges: bool = True
    two_hand_sweep: bool = True
    two_hand_minimum_distance: float = 0.025
    two_hand_approach_gain: float = 0.5
    near_hands_distance: float = 0.04
    near_hands_max_step: float = 0.05
    near_hands_iterations: int = 6
    velocity_limit: bool = True
    max_step: float = 0.15
    posture: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_POSTURE))

    def __post_init__(self) -> None:
        for name in (
            "elbow_position_cost",
            "wrist_position_cost",
            "wrist_orientation_cost",
            "posture_cost",
            "waist_posture_cost",
            "temporal_cost",
            "damping",
            "minimum_distance",
            "two_hand_minimum_distance",
            "detection_distance",
            "max_step",
        ):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise ConfigError(f"{name} must be finite and >= 0, got {v!r}")
        if self.max_iterations < 1:
            raise ConfigError(f"max_iterations must be >= 1, got {self.max_iterations}")


# IK-only proxy of fingers 2-5 of a Wuji-style hand, in the palm frame of the RIGHT hand
# (left: y mirrored) [m]: a box over the finger bases to the tips of the straight fingers
# (computed by FK from Wuji hand/body/mjcf/right.xml at q = 0: MCPs at z 0.074-0.092, tips at
# z <= 0.197, y from -0.057 to 0.044).
FINGERS_PROXY_HALF_SIZE = (0.018, 0.056, 0.06)
FINGERS_PROXY_POS = (-0.008, -0.0065, 0.14)
# default bounding-sphere radius of the per-frame hand envelopes [m]: mink's broadphase caches
# the model's radii, so the proxies carry one that covers any pose of the hand (tips <= 0.2 m
# from the palm); the Retargeter passes a tighter one measured on its hand models
ENVELOPE_RBOUND = 0.25


def arm_ik_model(
    spec: RobotSpec, *, coarse_hands: bool = True, envelope_rbound: float = ENVELOPE_RBOUND
) -> mujoco.MjModel:
    """The reduced QP model of ``spec``'s robot: only waist and arm joints remain.

    With ``coarse_hands`` and a Wuji-style hand, the hand's per-phalanx collision capsules
    are replaced, in this IK model only, by the palm box plus one box over fingers 2-5
    (the straight fingers) and one box for the thumb; :meth:`ArmIK.set_hand_envelope`
    resizes both to the hand pose of the frame being solved. This cuts the collision pairs
    the QP checks per iteration from 437 to about 60. The physics model is not changed.
    """
    mjspec = load_mjspec(spec.source, fix_base=spec.fix_base)
    keep = set(spec.groups["waist"]) | set(spec.groups["left_arm"]) | set(spec.groups["right_arm"])
    for j in list(mjspec.joints):
        if j.name not in keep:
            mjspec.delete(j)
    for k in list(mjspec.keys):
        mjspec.delete(k)
    if coarse_hands:
        for side in SIDES:
            palm = mjspec.body(f"{side}_palm_link")
            if not spec.groups[f"{side}_hand"] or palm is None:
                continue
            for g in mjspec.geoms:
                if "_finger" in g.parent.name and g.parent.name.startswith(side):
                    g.contype, g.conaffinity = 0, 0
            sign = 1.0 if side == "right" else -1.0
            x, y, z = FINGERS_PROXY_POS
            palm.add_geom(
                name=f"{side}_fingers_ik_proxy",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=list(FINGERS_PROXY_HALF_SIZE),
                pos=[x, sign * y, z],
                contype=1,
                conaffinity=1,
                group=4,
            )
            # the thumb's proxy: parked inside the palm box until a hand pose sets it
            # (ArmIK.set_hand_envelope)
            palm.add_geom(
                name=f"{side}_thumb_ik_proxy",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.005, 0.005, 0.005],
                pos=[0.0, 0.0, 0.04],
                contype=1,
                conaffinity=1,
                group=4,
            )
    model = compile_mjspec(mjspec, spec.source)
    for side in SIDES:
        for part in ("fingers", "thumb"):
            g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{side}_{part}_ik_proxy")
            if g >= 0:  # resized per frame: a bound that covers every size it can take
                model.geom_rbound[g] = envelope_rbound
    return model


def _collision_geoms(model: mujoco.MjModel, body: str, *, subtree: bool) -> list[int]:
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
    if bid < 0:
        raise RobotModelError(f"robot model lacks body {body!r} (needed for collision groups)")
    ids = mink.get_subtree_geom_ids(model, bid) if subtree else mink.get_body_geom_ids(model, bid)
    return [g for g in ids if model.geom_contype[g] or model.geom_conaffinity[g]]


_UNIT_X = np.array([1.0, 0.0, 0.0])


class DisplacementCollisionLimit(mink.Limit):
    """mink's CollisionAvoidanceLimit with its bound expressed on the QP's displacement.

    mink 1.3 solves for the displacement ``dq`` (its ConfigurationLimit and VelocityLimit
    bound ``dq``), but CollisionAvoidanceLimit returns ``gain * (d - d_min) / dt``, a
    velocity. For ``dt`` < 1 s that lets a pair close ``1/dt`` times the gap in one step,
    and geoms tunnel into each other (measured: 5.6 cm wrist interpenetration on a
    crossing motion at 24 fps). Evaluating the inner limit with ``dt = 1`` gives the
    intended ``n^T J dq <= gain * (d - d_min)``.

    mink also only forbids a pair closer than ``d_min`` (or already inside each other) from
    getting closer; it never pushes it apart. A pair starts a frame too close when a
    per-frame hand envelope (:meth:`ArmIK.set_hand_envelope`) grows into the other hand,
    and then stayed inside it for the whole sign (measured: thumb proxies 2-3 cm deep for 9
    frames). Here such a pair must separate by ``gain * (d_min - d)`` per iteration, at most
    ``max_separation`` [m] (so the QP stays feasible within the per-iteration trust region).
    """

    def __init__(
        self, inner: mink.CollisionAvoidanceLimit, *, max_separation: float = 0.005
    ) -> None:
        self.inner = inner
        self.max_separation = max_separation
        model = inner.model
        pairs = np.array(inner.geom_id_pairs, dtype=int).reshape(-1, 2)
        self._g1, self._g2 = pairs[:, 0], pairs[:, 1]
        self._b1, self._b2 = model.geom_bodyid[self._g1], model.geom_bodyid[self._g2]
        self._g1l, self._g2l = self._g1.tolist(), self._g2.tolist()
        # broadphase on bounding spheres, as mink's (its radii cached here too: ArmIK resizes
        # its hand envelopes within the bound it gave them); unbounded geoms always pass
        rb = model.geom_rbound
        reach = rb[self._g1] + rb[self._g2] + inner.collision_detection_distance
        self._reach2 = np.where((rb[self._g1] > 0) & (rb[self._g2] > 0), reach * reach, np.inf)
        self._fromto = np.zeros(6)
        self._jacp = np.zeros((model.nbody, 3, model.nv))
        self._jacr = np.zeros((model.nbody, 3, model.nv))

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float):
        """Rows ``sign * n^T (J(p2) - J(p1)) dq <= max(gain (d - d_min), -max_separation) +
        relaxation`` for every pair within the detection distance, ``d`` the signed distance
        and ``p1``, ``p2`` the closest points (``mj_geomDistance``), ``n`` from p1 to p2, sign
        -1 for ``d >= 0``: mink's CollisionAvoidanceLimit at ``dt = 1`` with the separation
        demand above. The point Jacobians come from one body Jacobian per body involved,
        ``J(p) = J_o + [J_r] x (p - x_body)`` (``tests/retarget/test_arm.py`` checks the rows
        against mink's own)."""
        del dt  # the bound is on the displacement, independent of the step duration
        inner = self.inner
        model, data = configuration.model, configuration.data
        distmax = inner.collision_detection_distance
        diff = data.geom_xpos[self._g1] - data.geom_xpos[self._g2]
        near = np.flatnonzero((diff * diff).sum(axis=1) <= self._reach2)
        fromto = self._fromto
        hits = []  # (pair index, signed distance, closest points p1 | p2)
        for idx in near.tolist():
            d = mujoco.mj_geomDistance(model, data, self._g1l[idx], self._g2l[idx], distmax, fromto)
            if abs(d - distmax) >= 1e-12:  # else beyond the detection distance
                hits.append((idx, d, fromto.copy()))
        if not hits:
            return mink.Constraint()
        idx = np.array([hit[0] for hit in hits])
        d = np.array([hit[1] for hit in hits])
        ft = np.array([hit[2] for hit in hits])
        p1, p2 = ft[:, :3], ft[:, 3:]
        b1, b2 = self._b1[idx], self._b2[idx]
        jacp, jacr = self._jacp, self._jacr
        for b in set(b1.tolist()) | set(b2.tolist()):
            mujoco.mj_jacBody(model, data, jacp[b], jacr[b], b)
        n = p2 - p1
        norm = np.sqrt((n * n).sum(axis=1))
        if norm.min() < mujoco.mjMINVAL:  # as mju_normalize3: coincident points give +x
            n[norm < mujoco.mjMINVAL] = _UNIT_X
            norm[norm < mujoco.mjMINVAL] = 1.0
        n /= norm[:, None]
        xpos = data.xpos
        # n . (J_o + J_r x r) for each end point = n J_o + (r x n) J_r, in one batched product
        coef = np.concatenate(
            [n, cross_rows(p2 - xpos[b2], n), cross_rows(n, p1 - xpos[b1])], axis=1
        )
        jac = np.concatenate([jacp[b2] - jacp[b1], jacr[b2], jacr[b1]], axis=1)  # (P, 9, nv)
        row = np.matmul(coef[:, None, :], jac)[:, 0]
        row[d >= 0] *= -1.0
        demand = inner.gain * (d - inner.minimum_distance_from_collisions)
        h = np.maximum(demand, -self.max_separation) + inner.bound_relaxation
        return mink.Constraint(G=row, h=h)


@dataclass
class ArmSolution:
    """Result of one frame. ``q`` is (17,) in :attr:`ArmIK.joint_names` order [rad]."""

    q: np.ndarray
    iterations: int
    failed: bool
    message: str = ""


class ArmIK:
    """Per-frame mink QP for waist + both arms (see the module docstring)."""

    def __init__(
        self,
        spec: RobotSpec,
        config: ArmIKConfig | None = None,
        *,
        envelope_rbound: float = ENVELOPE_RBOUND,
    ) -> None:
        """``envelope_rbound``: the largest half-diagonal [m] a hand envelope
        (:meth:`set_hand_envelope`) can have; the collision broadphase relies on it."""
        self.spec = spec
        self.envelope_rbound = float(envelope_rbound)
        self.config = cfg = config or ArmIKConfig()
        import qpsolvers

        if cfg.solver not in qpsolvers.available_solvers:
            raise UnknownSolverError(
                f"QP solver {cfg.solver!r} not available; installed: "
                f"{', '.join(sorted(qpsolvers.available_solvers))}"
            )
        self.model = model = arm_ik_model(spec, envelope_rbound=self.envelope_rbound)
        self.joint_names = tuple(
            n for n in (*WAIST_JOINTS, *arm_joint_names("left"), *arm_joint_names("right"))
            if n in set(spec.groups["waist"]) | set(spec.groups["left_arm"])
            | set(spec.groups["right_arm"])
        )  # fmt: skip
        jids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.joint_names]
        self.qpos_adr = model.jnt_qposadr[jids].astype(int)
        self.spec_index = np.array([spec.index(n) for n in self.joint_names])
        self.lower = spec.lower[self.spec_index]
        self.upper = spec.upper[self.spec_index]
        self.configuration = mink.Configuration(model)

        s = spec.sites
        self.elbow_tasks = [
            mink.FrameTask(s[f"{side}_elbow"], "site", position_cost=cfg.elbow_position_cost,
                           orientation_cost=0.0)
            for side in SIDES
        ]  # fmt: skip
        self.wrist_tasks = [
            mink.FrameTask(s[f"{side}_wrist"], "site", position_cost=cfg.wrist_position_cost,
                           orientation_cost=cfg.wrist_orientation_cost)
            for side in SIDES
        ]  # fmt: skip
        posture_cost = np.full(model.nv, cfg.posture_cost)
        for n in spec.groups["waist"]:
            posture_cost[model.jnt_dofadr[model.joint(n).id]] = cfg.waist_posture_cost
        self.posture_task = mink.PostureTask(model, cost=posture_cost)
        q_nom = self.clamp(np.array([cfg.posture.get(n, 0.0) for n in self.joint_names]))
        self.nominal = q_nom
        self.posture_task.set_target(self._qpos(q_nom))
        self.temporal_task = mink.PostureTask(model, cost=cfg.temporal_cost)
        self.tasks = [*self.elbow_tasks, *self.wrist_tasks, self.posture_task, self.temporal_task]

        # Limits: configuration, then the per-iteration box (velocity limit x dt, tightened
        # to the max_step trust region; built per dt), then collision avoidance.
        self.limits: list[mink.Limit] = [mink.ConfigurationLimit(model)]
        self._box_limits: dict[tuple[float, float], mink.Limit] = {}
        self._box_slot = None
        if cfg.velocity_limit or cfg.max_step > 0:
            self._box_slot = len(self.limits)
            self.limits.append(self._box_limit(1.0 / 24.0))
        self.collision_pairs: list[tuple[list[int], list[int]]] = []
        self.two_hand: TwoHandLimit | None = None
        self._collision_slot: int | None = None
        self._collision_variants: dict[bool, mink.Limit] = {}
        if cfg.collision_avoidance:
            body = _collision_geoms(model, "torso_link", subtree=False)
            arms = [
                _collision_geoms(model, f"{side}_shoulder_yaw_link", subtree=True) for side in SIDES
            ]
            self.collision_pairs = [(arms[0], arms[1]), (arms[0], body), (arms[1], body)]
            self._collision_slot = len(self.limits)
            self._collision_variants[False] = self._collision_limit(self.collision_pairs)
            self.limits.append(self._collision_variants[False])
            proxies = [[g for g in arm if model.geom(g).name.endswith("_ik_proxy")] for arm in arms]
            if cfg.two_hand_phalanges and all(proxies):
                # between the arms: the real geoms with mink (palm-palm included), the
                # phalanges against the other hand and arm with TwoHandLimit; the envelopes
                # only against the torso
                real = [[g for g in a if g not in p] for a, p in zip(arms, proxies, strict=True)]
                pairs = [(real[0], real[1]), (arms[0], body), (arms[1], body)]
                self._collision_variants[True] = self._collision_limit(pairs)
                self.two_hand = TwoHandLimit(
                    model,
                    n_parts=10,
                    sweep=cfg.two_hand_sweep,
                    approach_gain=cfg.two_hand_approach_gain,
                    minimum_distance=cfg.two_hand_minimum_distance,
                    detection_distance=cfg.detection_distance,
                    gain=cfg.collision_gain,
                )
        self._envelopes = {
            (side, part): g
            for side in SIDES
            for part in ("fingers", "thumb")
            if (g := mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{side}_{part}_ik_proxy"))
            >= 0
        }
        self.q = q_nom.copy()
        self._has_start = False
        self.configuration.update(self._qpos(self.q))
        self._fk_data = mujoco.MjData(model)  # scratch data of frames()
        self._fk_sites = {
            k: [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s[f"{side}_{k}"])
                for side in SIDES]
            for k in ("elbow", "wrist")
        }  # fmt: skip

    def _collision_limit(self, pairs: list[tuple[list[int], list[int]]]) -> mink.Limit:
        cfg = self.config
        return DisplacementCollisionLimit(
            mink.CollisionAvoidanceLimit(
                self.model,
                geom_pairs=pairs,
                minimum_distance_from_collisions=cfg.minimum_distance,
                collision_detection_distance=cfg.detection_distance,
                gain=cfg.collision_gain,
            )
        )

    def set_hand_segments(
        self,
        side: str,
        seg: np.ndarray,
        radii: np.ndarray,
        part: np.ndarray,
        primary: np.ndarray | None = None,
    ) -> bool:
        """Give one hand's phalanx capsules for the check between the hands
        (:class:`~robostar_retarget.two_hand.TwoHandLimit`): axes ``seg`` (N, 2, 3) in that
        hand's palm frame [m], radii (N,) [m], ``part`` (N,) 0-9 (the retargeter: one finger
        in one of two poses), ``primary`` (N,) bool the capsules of the pose sent. Once both
        hands are given, the QP checks them instead of the envelopes between the arms.

        Returns:
            False when the QP has no such check (``two_hand_phalanges`` off, no hand
            proxies, or no collision avoidance).
        """
        if self.two_hand is None:
            return False
        self.two_hand.set_hand(side, seg, radii, part, primary)
        return True

    def _box_limit(self, dt: float, max_step: float | None = None) -> mink.Limit:
        """mink VelocityLimit for iteration step ``dt`` [s] with ``|dq| <= max_step``
        (default ``config.max_step``)."""
        max_step = self.config.max_step if max_step is None else max_step
        key = (round(dt, 9), max_step)
        if key not in self._box_limits:
            cfg = self.config
            vel = (
                self.spec.velocity_limits[self.spec_index].copy()
                if cfg.velocity_limit
                else np.full(len(self.joint_names), np.inf)
            )
            if max_step > 0:
                vel = np.minimum(vel, max_step / dt)
            self._box_limits[key] = mink.VelocityLimit(
                self.model, dict(zip(self.joint_names, vel, strict=True))
            )
        return self._box_limits[key]

    def set_hand_envelope(
        self, side: str, fingers: np.ndarray, thumb: np.ndarray, radius: float
    ) -> bool:
        """Fit the IK proxies of one hand to its current pose (collision avoidance against
        the other arm and the torso then sees the fingers where they are, not straight).

        Args:
            side: ``"left"`` or ``"right"``.
            fingers, thumb: (N, 3) points on the phalanx axes of fingers 2-5 / of the thumb,
                in that hand's palm frame [m] (e.g. segment end points from its HandModel).
            radius: phalanx radius added around them [m].
        Returns:
            False when the IK model has no proxies for that side (nothing changed).
        """
        done = False
        for part, pts in (("fingers", fingers), ("thumb", thumb)):
            g = self._envelopes.get((side, part))
            pts = np.asarray(pts, dtype=float).reshape(-1, 3)
            if g is None or not np.isfinite(pts).all() or len(pts) == 0:
                continue
            lo, hi = pts.min(axis=0) - radius, pts.max(axis=0) + radius
            self.model.geom_pos[g] = 0.5 * (lo + hi)
            half = 0.5 * (hi - lo)
            diag = float(np.linalg.norm(half))
            if diag > self.envelope_rbound:  # never past the bound the broadphase assumes
                half *= self.envelope_rbound / diag
            self.model.geom_size[g] = half
            self.model.geom_quat[g] = (1.0, 0.0, 0.0, 0.0)
            done = True
        return done

    def _hands_near(self) -> bool:
        """True when the two hands' phalanges are within ``near_hands_distance`` at the
        configuration the QP starts from."""
        th = self.two_hand
        if th is None or not th.active or self.limits[-1] is not th:
            return False
        return th.start_clearance < self.config.near_hands_distance

    def _hands_inside(self) -> bool:
        """True when a pair of the two hands is over 1 mm inside the margin now."""
        th = self.two_hand
        clearance = float(th.closest(self.configuration.data)[0].min())
        return clearance < th.minimum_distance - 1e-3

    def _select_collision(self) -> None:
        """Envelopes between the hands until both hands' phalanges are given, then those."""
        if self._collision_slot is None:
            return
        exact = self.two_hand is not None and self.two_hand.active
        limits = [lim for lim in self.limits if not isinstance(lim, TwoHandLimit)]
        limits[self._collision_slot] = self._collision_variants[exact]
        if exact:
            limits.append(self.two_hand)
        self.limits = limits

    def clamp(self, q: np.ndarray) -> np.ndarray:
        """Clip (..., 17) arm joint angles to their limits [rad]."""
        return np.clip(q, self.lower, self.upper)

    def _qpos(self, q: np.ndarray) -> np.ndarray:
        qpos = self.model.qpos0.copy()
        qpos[self.qpos_adr] = q
        return qpos

    def reset(self, q: np.ndarray | None = None) -> None:
        """Set the warm start / temporal reference (default: the nominal posture)."""
        self.q = self.clamp(self.nominal if q is None else np.asarray(q, float)).copy()
        self.configuration.update(self._qpos(self.q))
        self._has_start = False  # the first frame of a sentence has no path into it

    def solve(
        self,
        elbow: np.ndarray,
        wrist: np.ndarray,
        wrist_rotation: np.ndarray,
        dt: float,
        *,
        max_iterations: int | None = None,
    ) -> ArmSolution:
        """Solve one frame from the current state; never raises on QP failure.

        Args:
            elbow, wrist: (2, 3) left/right targets, robot task space [m].
            wrist_rotation: (2, 3, 3) world-from-palm orientation targets.
            dt: frame period [s] (the velocity limit allows ``v_max * dt`` per frame).
            max_iterations: override of ``config.max_iterations`` (e.g. to settle the first
                frame of a sentence).
        Returns:
            the solution (on failure ``q`` is the previous solution, ``failed`` is True).
        """
        cfg = self.config
        q_prev = self.q.copy()
        for i, side_task in enumerate(self.elbow_tasks):
            side_task.set_target(mink.SE3.from_translation(elbow[i]))
        for i, side_task in enumerate(self.wrist_tasks):
            side_task.set_target(
                mink.SE3.from_rotation_and_translation(
                    mink.SO3.from_matrix(wrist_rotation[i]), wrist[i]
                )
            )
        self.temporal_task.set_target(self._qpos(q_prev))
        self.configuration.update(self._qpos(q_prev))
        iterations = 0
        try:
            n_iter = cfg.max_iterations if max_iterations is None else max(1, max_iterations)
            max_step = cfg.max_step
            self._select_collision()
            if self.two_hand is not None:  # its swept-path margin starts at the last frame
                self.two_hand.set_start(self.configuration.data, sweep=self._has_start)
                self._has_start = True
            near = max_iterations is None and self._hands_near()
            if near:
                n_iter = max(n_iter, cfg.near_hands_iterations)
                max_step = min(max_step, cfg.near_hands_max_step) if max_step > 0 else 0.0
            sub_dt = dt / n_iter  # the velocity limit then bounds the whole frame's motion
            if self._box_slot is not None:
                self.limits[self._box_slot] = self._box_limit(sub_dt, max_step)
            for _ in range(n_iter):
                v = self._step(sub_dt)
                self.configuration.integrate_inplace(v, sub_dt)
                iterations += 1
                if np.max(np.abs(v)) * sub_dt < cfg.tolerance and not (
                    near and self._hands_inside()
                ):  # near the other hand: go on while inside its margin
                    break
            q = self.configuration.q[self.qpos_adr]
            if not np.all(np.isfinite(q)):
                raise FloatingPointError("QP produced a non-finite configuration")
        except Exception as exc:
            self.configuration.update(self._qpos(q_prev))
            return ArmSolution(q=q_prev, iterations=iterations, failed=True, message=str(exc))
        self.q = self.clamp(q)
        return ArmSolution(q=self.q.copy(), iterations=iterations, failed=False)

    def _step(self, dt: float) -> np.ndarray:
        """One QP iteration's velocity. Where the two-hand rows make it infeasible (their
        separation demands can conflict, e.g. a finger of the last pose and of this one inside
        the other hand from opposite sides), the iteration is solved again with the rows of
        the pose sent only, then with those only keeping pairs from getting closer, then
        without them."""
        cfg = self.config
        th = self.two_hand if self.two_hand is not None and self.two_hand.active else None

        def solve() -> np.ndarray:
            return mink.solve_ik(
                self.configuration, self.tasks, dt, cfg.solver, damping=cfg.damping,
                limits=self.limits,
            )  # fmt: skip

        for relax in (None, "primary", "hold", "off") if th is not None else (None,):
            if th is not None:
                th.relax = relax
            try:
                return solve()
            except mink.NoSolutionFound:
                if th is None or relax == "off":
                    break
            finally:
                if th is not None:
                    th.relax = None
        # last: the full trust region (a near-hands frame's smaller one can leave no room
        # for the collision rows' separation demands), and no pair asked to separate, only
        # not to get closer: then standing still is feasible
        box = self.limits[self._box_slot] if self._box_slot is not None else None
        if box is not None:
            self.limits[self._box_slot] = self._box_limit(dt)
        pairs = self.limits[self._collision_slot] if self._collision_slot is not None else None
        if pairs is None and th is None:
            raise mink.NoSolutionFound(cfg.solver)
        separation = pairs.max_separation if pairs is not None else 0.0
        if pairs is not None:
            pairs.max_separation = 0.0
        if th is not None:
            th.relax = "hold"
        try:
            return solve()
        finally:
            if box is not None:
                self.limits[self._box_slot] = box
            if pairs is not None:
                pairs.max_separation = separation
            if th is not None:
                th.relax = None

    def frames(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Task-space FK of (T, 17) arm joint angles.

        Returns ``elbow`` (T, 2, 3), ``wrist`` (T, 2, 3) [m] and ``wrist_rotation``
        (T, 2, 3, 3) of the elbow/wrist sites in the robot task space.
        """
        q = np.atleast_2d(q)
        data, sid = self._fk_data, self._fk_sites
        T = q.shape[0]
        out = {
            "elbow": np.empty((T, 2, 3)),
            "wrist": np.empty((T, 2, 3)),
            "wrist_rotation": np.empty((T, 2, 3, 3)),
        }
        qpos = self.model.qpos0.copy()
        for t in range(T):
            qpos[self.qpos_adr] = q[t]
            data.qpos[:] = qpos
            mujoco.mj_kinematics(self.model, data)
            out["elbow"][t] = data.site_xpos[sid["elbow"]]
            out["wrist"][t] = data.site_xpos[sid["wrist"]]
            out["wrist_rotation"][t] = data.site_xmat[sid["wrist"]].reshape(2, 3, 3)
        return out

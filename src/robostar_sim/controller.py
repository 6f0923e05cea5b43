"""Joint-reference following and torque PD, shared by the simulator and the hardware bridge.

Two pieces, both plain numpy and both working on the robot's joint vector in a fixed name order:

* :class:`JointReferenceFollower` turns a stream of timestamped joint references (names +
  positions [rad] + optional velocities [rad/s]) into a desired pose at the control rate:
  interpolation, joint-limit clamping, a velocity-limited ramp from the current pose to the first
  reference of a sentence, per-step velocity clamping, and the staleness behaviour (reference
  stream ran dry for longer than a timeout -> hold the last pose, then ramp the stiffness down to a
  damped stop).
* :class:`TorquePD` turns desired and measured joint states into saturated joint torques [N·m].

Time is in seconds [s] on the clock of the reference stamps: simulation time for offline runs
(`G1Sim.track`), ROS time behind the nodes (the retargeter stamps each reference with the time
the robot should be at that pose).
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from robostar_core.params import Param
from robostar_core.robot import limit_vector
from robostar_sim.exceptions import (
    ConfigError,
    InvalidReferenceError,
    ShapeMismatchError,
    UnknownJointError,
)
from robostar_sim.joints import group_values

__all__ = [
    "FollowerCommand",
    "FollowerConfig",
    "FollowerState",
    "JointReferenceFollower",
    "TorquePD",
    "segment_acceleration",
]


class FollowerState(enum.Enum):
    """What the follower is doing."""

    IDLE = "idle"  # no reference yet: hold the pose measured at start-up
    RAMP_IN = "ramp_in"  # velocity-limited move from the current pose to a sentence's first frame
    TRACKING = "tracking"  # following the reference stream
    HOLD = "hold"  # stream stale: hold the last commanded pose at full stiffness
    STOPPING = "stopping"  # stiffness ramps to zero, damping stays
    STOPPED = "stopped"  # damping only


@dataclass(frozen=True)
class FollowerConfig:
    """Options of :class:`JointReferenceFollower`.

    Attributes:
        reference_timeout_s: The stream counts as stale once playback has run this long past the
            newest reference [s]; a gap this long between two references starts a new sentence.
        hold_s: How long a stale stream holds the last pose at full stiffness [s].
        stop_ramp_s: Duration of the stiffness ramp from full to zero after the hold [s].
        ramp_in_velocity: Joint speed of the ramp to a sentence's first frame [rad/s].
        ramp_in_tolerance: Ramp-in ends when every joint is this close to the first frame [rad].
    """

    reference_timeout_s: float = 0.25
    hold_s: float = 0.5
    stop_ramp_s: float = 1.0
    ramp_in_velocity: float = 0.5
    ramp_in_tolerance: float = 1e-4

    def __post_init__(self) -> None:
        for field in ("reference_timeout_s", "hold_s", "stop_ramp_s"):
            value = getattr(self, field)
            if not np.isfinite(value) or value < 0:
                raise ConfigError(f"FollowerConfig.{field} must be finite and >= 0, got {value!r}")
        if not np.isfinite(self.ramp_in_velocity) or self.ramp_in_velocity <= 0:
            raise ConfigError(
                "FollowerConfig.ramp_in_velocity must be > 0 [rad/s], "
                f"got {self.ramp_in_velocity!r}"
            )


# The node parameters of the reference follower and the PD gains, shared by the simulator
# node and the hardware bridge node (one description, one set of constraints).
TRACKING_PARAMETERS: dict[str, Param] = {
    "kp_scale": Param(1.0, "multiplier on the per-group stiffness gains", positive=True),
    "kd_scale": Param(1.0, "multiplier on the per-group damping gains", positive=True),
    "reference_timeout_s": Param(0.25, "reference stream stale after this long [s]", positive=True),
    "hold_s": Param(0.5, "hold the last pose this long when references are stale [s]", min=0.0),
    "stop_ramp_s": Param(1.0, "then ramp the stiffness to zero over this long [s]", min=0.0),
    "ramp_in_velocity": Param(
        0.5, "joint speed of the ramp to a sentence's first frame [rad/s]", positive=True
    ),
}


def follower_config(params: Mapping[str, Any]) -> FollowerConfig:
    """The :class:`FollowerConfig` of a node's :data:`TRACKING_PARAMETERS` values."""
    return FollowerConfig(
        reference_timeout_s=float(params["reference_timeout_s"]),
        hold_s=float(params["hold_s"]),
        stop_ramp_s=float(params["stop_ramp_s"]),
        ramp_in_velocity=float(params["ramp_in_velocity"]),
    )


@dataclass(frozen=True, slots=True)
class FollowerCommand:
    """Desired joint state for one control step.

    Attributes:
        q: Desired positions [rad], shape (n,), always inside the joint limits.
        dq: Desired velocities [rad/s], shape (n,), within the velocity limits.
        kp_scale: Multiplier of the stiffness gains, in [0, 1].
        kd_scale: Multiplier of the damping gains, in [0, 1].
        state: The follower state that produced this command.
        ddq: The reference's acceleration [rad/s²], shape (n,), while TRACKING (the second
            derivative of the interpolated segment; for an inverse-dynamics feed-forward), else
            None.
    """

    q: np.ndarray
    dq: np.ndarray
    kp_scale: float
    kd_scale: float
    state: FollowerState
    ddq: np.ndarray | None = None


@dataclass
class _Sample:
    stamp: float  # [s]
    q: np.ndarray  # (n,) [rad], NaN where the first frame of a sentence left a joint unnamed
    dq: np.ndarray | None  # (n,) [rad/s] or None


class JointReferenceFollower:
    """Interpolates a timestamped joint-reference stream at the control rate, safely.

    Args:
        names: Robot joint names, in the order of every vector this class takes and returns.
        lower: Lower position limits [rad], shape (n,).
        upper: Upper position limits [rad], shape (n,).
        max_velocity: Velocity limits [rad/s], shape (n,); default: the ``command_velocity``
            column of the joint-limit table (:mod:`robostar_core.robot`).
        config: Timing and ramp options.

    Stamps are absolute: a reference's pose is commanded at its stamp (the retargeter publishes
    references ahead of their stamps), linearly interpolated between frames (cubic Hermite when
    both frames carry velocities), the last frame held until the stream goes stale.

    A *sentence* is a run of references without a gap longer than the timeout. Its first frame is
    reached by a velocity-limited ramp from the current pose; when that ramp ends after the first
    stamp, the whole sentence is played late by the difference, so no frame is skipped. References
    may name a subset of the joints; the others keep their previous reference (on a sentence's
    first frame: the current pose).
    """

    def __init__(
        self,
        names: Sequence[str],
        lower: np.ndarray,
        upper: np.ndarray,
        *,
        max_velocity: np.ndarray | None = None,
        config: FollowerConfig | None = None,
    ) -> None:
        self.names = tuple(names)
        n = len(self.names)
        if len(set(self.names)) != n:
            raise ShapeMismatchError(f"joint names must be unique, got {list(self.names)}")
        self.lower = _vector(lower, n, "lower", allow_inf=True)
        self.upper = _vector(upper, n, "upper", allow_inf=True)
        if np.any(self.lower > self.upper):
            bad = self.names[int(np.argmax(self.lower > self.upper))]
            raise ShapeMismatchError(f"lower limit above upper limit for joint {bad!r}")
        vmax = (
            limit_vector(self.names, "command_velocity") if max_velocity is None else max_velocity
        )
        self.max_velocity = _vector(vmax, n, "max_velocity")
        self._neg_vmax = -self.max_velocity
        self._step_dt = -1.0  # dt of the cached per-step position limits
        self._step_lo = self._step_hi = self.max_velocity
        self.config = config or FollowerConfig()
        self._index = {name: i for i, name in enumerate(self.names)}
        self._buffer: deque[_Sample] = deque()
        self._state = FollowerState.IDLE
        self._q_cmd: np.ndarray | None = None  # last commanded position (n,)
        self._t_last: float | None = None  # time of the last update [s]
        self._offset = 0.0  # playback time = now - offset
        self._ramp_target: np.ndarray | None = None
        self._stale_since: float | None = None
        self._new_sentence = False
        self._segment_ab: tuple[_Sample, _Sample] | None = None
        self._segment: tuple[np.ndarray, ...] = ()
        self._zero = np.zeros(n)  # zero coefficients of a held sample (shared, never written)
        self._named = np.zeros(n, dtype=bool)  # joints the current sentence's references name
        self.clamped_entries = 0  # reference entries clamped into the joint limits so far

    # ------------------------------------------------------------------ input
    @property
    def state(self) -> FollowerState:
        """Current state."""
        return self._state

    def playback_time(self, now: float) -> float | None:
        """Reference-stream time being played at `now` [s]; None unless tracking."""
        if self._state is not FollowerState.TRACKING:
            return None
        return now - self._offset

    def add_reference(
        self,
        stamp: float,
        names: Sequence[str],
        positions: Sequence[float] | np.ndarray,
        velocities: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        """Add one reference frame.

        Args:
            stamp: Time at which the robot should be at this pose [s] (same clock as `update`).
            names: Joint names of the entries (any subset of the robot's joints, any order).
            positions: Positions [rad], shape (len(names),); clamped into the joint limits.
            velocities: Optional velocities [rad/s], shape (len(names),); clamped to the limits.

        Raises:
            UnknownJointError: A name is not a robot joint.
            ShapeMismatchError: Lengths disagree, or a name repeats.
            InvalidReferenceError: Non-finite values or stamp, or a stamp not after the previous.
        """
        names = list(names)
        q_in = np.asarray(positions, dtype=np.float64).reshape(-1)
        if q_in.shape[0] != len(names):
            raise ShapeMismatchError(f"{len(names)} names but {q_in.shape[0]} positions")
        if len(set(names)) != len(names):
            raise ShapeMismatchError(f"repeated joint names in reference: {names}")
        dq_in = None
        if velocities is not None and len(velocities) > 0:
            dq_in = np.asarray(velocities, dtype=np.float64).reshape(-1)
            if dq_in.shape[0] != len(names):
                raise ShapeMismatchError(f"{len(names)} names but {dq_in.shape[0]} velocities")
            if not np.all(np.isfinite(dq_in)):
                raise InvalidReferenceError(f"non-finite velocity in reference: {dq_in.tolist()}")
        if not np.all(np.isfinite(q_in)):
            raise InvalidReferenceError(f"non-finite position in reference: {q_in.tolist()}")
        if not np.isfinite(stamp):
            raise InvalidReferenceError(f"non-finite reference stamp {stamp!r}")
        idx = np.array([self._lookup(name) for name in names], dtype=np.int64)

        starts_sentence = (
            self._state
            in (
                FollowerState.IDLE,
                FollowerState.HOLD,
                FollowerState.STOPPING,
                FollowerState.STOPPED,
            )
            and not self._new_sentence
        )
        if self._buffer and not starts_sentence:
            last = self._buffer[-1]
            if stamp <= last.stamp:
                raise InvalidReferenceError(
                    f"reference stamp {stamp!r} is not after the previous one {last.stamp!r}"
                )
            if stamp - last.stamp > self.config.reference_timeout_s:
                starts_sentence = True
        if starts_sentence:
            self._buffer.clear()
            self._new_sentence = True
            self._named[:] = False
            base = np.full(len(self.names), np.nan)
        elif self._buffer:
            base = self._buffer[-1].q.copy()
        else:
            base = np.full(len(self.names), np.nan)

        self._named[idx] = True
        clamped = np.clip(q_in, self.lower[idx], self.upper[idx])
        self.clamped_entries += int(np.count_nonzero(clamped != q_in))
        q = base
        q[idx] = clamped
        dq = None
        if dq_in is not None:
            dq = np.zeros(len(self.names))
            dq[idx] = np.clip(dq_in, -self.max_velocity[idx], self.max_velocity[idx])
        self._buffer.append(_Sample(float(stamp), q, dq))

    def seed(self, indices: Sequence[int] | np.ndarray, q: Sequence[float] | np.ndarray) -> None:
        """Take the measured pose of joints whose state arrived late (e.g. a hand driver that
        started after the robot) as their commanded pose, so their first command is where they
        are; later commands move from there under the velocity limit. No effect before the first
        :meth:`update` (which starts from the measured pose anyway)."""
        if self._q_cmd is None:
            return
        idx = np.asarray(indices, dtype=np.int64)
        q = np.clip(np.asarray(q, dtype=np.float64), self.lower[idx], self.upper[idx])
        self._q_cmd[idx] = q
        # joints the current sentence never named hold "the current pose": that is this one
        unnamed = ~self._named[idx]
        held, q_held = idx[unnamed], q[unnamed]
        for sample in self._buffer:
            sample.q[held] = q_held
        if self._ramp_target is not None:
            self._ramp_target[held] = q_held
        self._segment_ab = None  # the cached interpolation coefficients saw the old values

    # ----------------------------------------------------------------- output
    def update(self, now: float, q_measured: np.ndarray) -> FollowerCommand:
        """Desired joint state at time `now` [s], given the measured positions (n,) [rad]."""
        q_meas = np.asarray(q_measured, dtype=np.float64)
        if q_meas.shape != self.lower.shape or not np.isfinite(q_meas).all():
            q_meas = _vector(q_measured, len(self.names), "q_measured")  # raises the named error
        if self._q_cmd is None:
            self._q_cmd = np.clip(q_meas, self.lower, self.upper)
        dt = self._advance_clock(now)

        if self._new_sentence:
            self._start_ramp_in(q_meas)
        if self._state is FollowerState.IDLE:
            return self._command(self._q_cmd, np.zeros_like(self._q_cmd), 1.0)
        if self._state is FollowerState.RAMP_IN:
            return self._ramp_in(now, dt)
        if self._state is FollowerState.TRACKING:
            t_play = now - self._offset
            if self._stream_stale(t_play):
                self._state = FollowerState.HOLD
                self._stale_since = now
            else:
                s, h, coeffs = self._segment_at(t_play)
                q_des, dq_des = _interpolate(s, h, coeffs)
                cmd = self._limited(q_des, dq_des, dt, 1.0)
                return replace(cmd, ddq=segment_acceleration(s, h, coeffs))
        return self._stale(now)

    def tracking_segment(
        self, now: float
    ) -> tuple[float, float, tuple[np.ndarray, ...], bool, np.ndarray, np.ndarray] | None:
        """The inputs of the compiled tracking tick (:mod:`robostar_sim.tick`) at `now` [s].

        The fast path of :meth:`update`: when the follower is plainly TRACKING (no new sentence,
        stream not stale) it advances the clock and the reference buffer exactly as `update`
        would and returns ``(s, h, (c0, c1, c2, c3), limit_step, step_hi, q_cmd)``: segment phase,
        segment length [s], segment coefficients, whether the per-period velocity limit applies
        (dt > 0), that limit [rad] and the last commanded position, which the tick overwrites
        with the new command. Otherwise it changes nothing and returns None: call `update`.
        """
        if (
            self._state is not FollowerState.TRACKING
            or self._new_sentence
            or self._q_cmd is None
            or self._stream_stale(now - self._offset)
        ):
            return None
        dt = self._advance_clock(now)
        s, h, coeffs = self._segment_at(now - self._offset)
        step_hi = self._step_limit(dt) if dt > 0 else self._step_hi
        return s, h, coeffs, dt > 0, step_hi, self._q_cmd

    # ---------------------------------------------------------------- helpers
    def _lookup(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise UnknownJointError(name, self.names) from None

    def _start_ramp_in(self, q_meas: np.ndarray) -> None:
        self._new_sentence = False
        first = self._buffer[0]
        assert self._q_cmd is not None
        current = self._q_cmd
        if self._state in (FollowerState.STOPPING, FollowerState.STOPPED):
            current = _clip(q_meas, self.lower, self.upper)  # the arm may have moved meanwhile
        for sample in self._buffer:  # joints unnamed so far in the sentence keep the current pose
            missing = np.isnan(sample.q)
            sample.q[missing] = current[missing]
        self._q_cmd = current.copy()
        self._ramp_target = first.q.copy()
        self._state = FollowerState.RAMP_IN

    def _ramp_in(self, now: float, dt: float) -> FollowerCommand:
        assert self._ramp_target is not None and self._q_cmd is not None
        step = self.config.ramp_in_velocity * dt
        delta = np.clip(self._ramp_target - self._q_cmd, -step, step)
        q = self._q_cmd + delta
        dq = delta / dt if dt > 0 else np.zeros_like(q)
        if np.max(np.abs(self._ramp_target - q)) <= self.config.ramp_in_tolerance:
            q = self._ramp_target.copy()
            self._state = FollowerState.TRACKING
            # absolute stamps; a sentence whose first stamp passed during the ramp plays late
            self._offset = max(0.0, now - self._buffer[0].stamp)
        self._q_cmd = q
        return self._command(q, dq, 1.0)

    def _advance_clock(self, now: float) -> float:
        """Record an update at `now` [s]; the time since the previous one [s] (0 on the first)."""
        dt = 0.0 if self._t_last is None else max(0.0, now - self._t_last)
        self._t_last = now
        return dt

    def _stream_stale(self, t_play: float) -> bool:
        """Playback time `t_play` [s] has run more than the timeout past the newest reference."""
        return t_play - self._buffer[-1].stamp > self.config.reference_timeout_s

    def _step_limit(self, dt: float) -> np.ndarray:
        """Largest position change per step of dt > 0 [s]: max_velocity · dt [rad] (cached: the
        control period is nearly always the same; `_step_lo` is its negative)."""
        if dt != self._step_dt:
            self._step_dt = dt
            self._step_hi = self.max_velocity * dt
            self._step_lo = -self._step_hi
        return self._step_hi

    def _segment_at(self, t: float) -> tuple[float, float, tuple[np.ndarray, ...]]:
        """``(s, h, (c0, c1, c2, c3))``: phase, length [s] and coefficients of the reference
        segment at playback time t. Before the first / after the last sample the sample is held:
        the constant segment (s = 0, h = 1, c1 = c2 = c3 = 0)."""
        buf = self._buffer
        while len(buf) >= 2 and buf[1].stamp <= t:
            buf.popleft()  # keep the sample at or before t as the first
        a = buf[0]
        if len(buf) == 1 or t <= a.stamp:
            return 0.0, 1.0, (a.q, self._zero, self._zero, self._zero)
        b = buf[1]
        h = b.stamp - a.stamp
        return (t - a.stamp) / h, h, self._segment_coefficients(a, b, h)

    def _segment_coefficients(self, a: _Sample, b: _Sample, h: float) -> tuple[np.ndarray, ...]:
        """q(s) = c0 + c1 s + c2 s² + c3 s³ on s ∈ [0, 1] between samples a and b (cached).

        Cubic Hermite when both samples carry velocities (tangents h·dq), else linear (c2 = c3 =
        0). Computed once per segment: the 500 Hz loop then needs a handful of array operations.
        """
        cached = self._segment_ab
        if cached is None or cached[0] is not a or cached[1] is not b:  # identity, not id():
            # holding the pair keeps it alive, so a new sample can never alias a cached one
            if a.dq is not None and b.dq is not None:
                m0, m1 = h * a.dq, h * b.dq
                coeffs = (a.q, m0, 3.0 * (b.q - a.q) - 2.0 * m0 - m1, 2.0 * (a.q - b.q) + m0 + m1)
            else:
                zero = np.zeros_like(a.q)
                coeffs = (a.q, b.q - a.q, zero, zero)
            self._segment_ab, self._segment = (a, b), coeffs
        return self._segment

    def _limited(
        self, q_des: np.ndarray, dq_des: np.ndarray, dt: float, kp_scale: float
    ) -> FollowerCommand:
        assert self._q_cmd is not None
        if dt > 0:
            step_hi = self._step_limit(dt)
            q_des = self._q_cmd + _clip(q_des - self._q_cmd, self._step_lo, step_hi)
        q_des = _clip(q_des, self.lower, self.upper)
        self._q_cmd = q_des
        return self._command(q_des, dq_des, kp_scale)

    def _stale(self, now: float) -> FollowerCommand:
        assert self._q_cmd is not None and self._stale_since is not None
        elapsed = now - self._stale_since
        cfg = self.config
        if elapsed < cfg.hold_s:
            self._state = FollowerState.HOLD
            kp_scale = 1.0
        elif cfg.stop_ramp_s > 0 and elapsed < cfg.hold_s + cfg.stop_ramp_s:
            self._state = FollowerState.STOPPING
            kp_scale = 1.0 - (elapsed - cfg.hold_s) / cfg.stop_ramp_s
        else:
            self._state = FollowerState.STOPPED
            kp_scale = 0.0
        return self._command(self._q_cmd, np.zeros_like(self._q_cmd), kp_scale)

    def _command(self, q: np.ndarray, dq: np.ndarray, kp_scale: float) -> FollowerCommand:
        return FollowerCommand(
            q=_clip(q, self.lower, self.upper),
            dq=_clip(dq, self._neg_vmax, self.max_velocity),
            kp_scale=min(1.0, max(0.0, float(kp_scale))),
            kd_scale=1.0,
            state=self._state,
        )


class TorquePD:
    """Joint-space PD with optional feed-forward, torque saturation and a motor torque-speed
    envelope.

    tau = kp_scale·kp·(q* - q) + kd_scale·kd·(dq* - dq) + (tau_ff + d_ff·dq*)
    tau = clip(tau, max(-tau_max, -tau_max·(1 + dq/v_m)), min(tau_max, tau_max·(1 - dq/v_m)))

    ``d_ff`` is a viscous feed-forward: the model's passive joint damping, compensated at the
    desired velocity (part of the inverse dynamics of the reference; without it a finger with
    0.005 N·m·s/rad of damping on a 0.3 N·m/rad servo lags 0.1 rad behind a 6 rad/s reference).

    The envelope is the DC-motor model of Isaac Lab's ``isaaclab.actuators.DCMotor`` (torque
    available in the direction of motion falls linearly from the limit at rest to zero at the
    motor's speed limit v_m; braking stays available), with its saturation torque set to the
    torque limit, because the vendors publish no stall torque for these motors: the motor is
    never stronger than the plain clip, and its own torque cannot drive it past v_m. A joint
    without a speed limit gets the plain clip ``[-tau_max, tau_max]``.

    The optional speed guard (``guard_speed`` v_g, ``guard_gain`` k_g > 0 per joint) is the
    controller's own speed limit on top of the motor's: above v_g the torque may only brake,
    with at least k_g·(|dq| - v_g), and below it the torque that would accelerate a joint
    beyond v_g is cut to k_g·(v_g - |dq|):

    hi = max(min(hi, k_g·(v_g - dq)), -tau_max);  lo = min(max(lo, -k_g·(v_g + dq)), tau_max)

    Args:
        kp: Stiffness per joint [N·m/rad], shape (n,).
        kd: Damping per joint [N·m·s/rad], shape (n,).
        torque_limit: Symmetric torque limit per joint [N·m], shape (n,), > 0.
        speed_limit: Motor speed limit per joint [rad/s], shape (n,), > 0 (``inf`` for none);
            default: no envelope.
        guard_speed: Speed guard per joint [rad/s], shape (n,) (ignored where the gain is 0);
            with ``guard_gain``, default none.
        guard_gain: Speed-guard gain per joint [N·m·s/rad], shape (n,), >= 0 (0: no guard).
    """

    def __init__(
        self,
        kp: np.ndarray,
        kd: np.ndarray,
        torque_limit: np.ndarray,
        speed_limit: np.ndarray | None = None,
        *,
        guard_speed: np.ndarray | None = None,
        guard_gain: np.ndarray | None = None,
    ) -> None:
        self.kp = np.asarray(kp, dtype=np.float64).reshape(-1)
        n = self.kp.shape[0]
        self.kd = _vector(kd, n, "kd")
        self.torque_limit = _vector(torque_limit, n, "torque_limit")
        if np.any(self.kp < 0) or np.any(self.kd < 0):
            raise ConfigError(f"gains must be >= 0, got kp {self.kp.min()} / kd {self.kd.min()}")
        if np.any(self.torque_limit <= 0):
            raise ConfigError(f"torque limits must be > 0, got {self.torque_limit.tolist()}")
        if speed_limit is None:
            self.inv_speed = np.zeros(n)
        else:
            v = _vector(speed_limit, n, "speed_limit", allow_inf=True)
            if np.any(v <= 0):
                raise ConfigError(f"speed limits must be > 0, got {v.tolist()}")
            self.inv_speed = 1.0 / v  # 0 where inf: the plain clip
        if (guard_speed is None) != (guard_gain is None):
            raise ConfigError("guard_speed and guard_gain go together")
        if guard_speed is None:
            self.guard_speed, self.guard_gain = np.zeros(n), np.zeros(n)
        else:
            self.guard_speed = _vector(guard_speed, n, "guard_speed")
            self.guard_gain = _vector(guard_gain, n, "guard_gain")
            if np.any(self.guard_gain < 0) or np.any(self.guard_speed[self.guard_gain > 0] <= 0):
                raise ConfigError("guard gains must be >= 0 and guarded speeds > 0")
        self._guarded = bool(np.any(self.guard_gain > 0))

    @classmethod
    def from_names(
        cls,
        names: Sequence[str],
        torque_limit: np.ndarray,
        *,
        kp_scale: float = 1.0,
        kd_scale: float = 1.0,
        speed_limit: np.ndarray | None = None,
        guard_speed: np.ndarray | None = None,
        guard_gain: np.ndarray | None = None,
    ) -> TorquePD:
        """PD with the per-group default gains of :mod:`robostar_sim.joints`, scaled (the
        envelope and the speed guard as in the constructor)."""
        return cls(
            kp_scale * group_values(names, "kp"),
            kd_scale * group_values(names, "kd"),
            torque_limit,
            speed_limit,
            guard_speed=guard_speed,
            guard_gain=guard_gain,
        )

    def compute(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_des: np.ndarray,
        dq_des: np.ndarray,
        *,
        kp_scale: float = 1.0,
        kd_scale: float = 1.0,
        tau_ff: np.ndarray | None = None,
        d_ff: np.ndarray | None = None,
    ) -> np.ndarray:
        """Saturated joint torques [N·m], shape (n,)."""
        kp = self.kp if kp_scale == 1.0 else kp_scale * self.kp  # skip no-op scalings at 500 Hz
        kd = self.kd if kd_scale == 1.0 else kd_scale * self.kd
        tau = kp * (q_des - q) + kd * (dq_des - dq)
        if d_ff is not None:  # (tau_ff + d_ff·dq*) summed first, as the compiled tick does
            tau += d_ff * dq_des if tau_ff is None else tau_ff + d_ff * dq_des
        elif tau_ff is not None:
            tau += tau_ff
        tl, inv = self.torque_limit, self.inv_speed
        hi = np.minimum(tl, tl * (1.0 - dq * inv))
        lo = np.maximum(-tl, -tl * (1.0 + dq * inv))
        if self._guarded:  # the speed guard, where its gain is > 0 (as the compiled tick)
            g, vg = self.guard_gain, self.guard_speed
            on = g > 0
            hi = np.where(on, np.maximum(np.minimum(hi, g * (vg - dq)), -tl), hi)
            lo = np.where(on, np.minimum(np.maximum(lo, -g * (vg + dq)), tl), lo)
        return _clip(tau, lo, hi)


def _interpolate(
    s: float, h: float, coeffs: tuple[np.ndarray, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Reference position [rad] and velocity [rad/s] at phase s of a segment of length h [s]:
    cubic Hermite if both ends have velocities, else linear (the compiled tick of
    :mod:`robostar_sim.tick` evaluates the same two lines)."""
    c0, c1, c2, c3 = coeffs
    q = c0 + s * (c1 + s * (c2 + s * c3))  # Horner
    dq = (c1 + s * (2.0 * c2 + 3.0 * s * c3)) / h
    return q, dq


def segment_acceleration(s: float, h: float, coeffs: tuple[np.ndarray, ...]) -> np.ndarray:
    """Second time derivative [rad/s²] of a reference segment ``q(s) = c0 + c1 s + c2 s² + c3 s³``
    of length h [s] at phase s: ``(2 c2 + 6 s c3) / h²`` (zero on a linear or held segment)."""
    _, _, c2, c3 = coeffs
    return (2.0 * c2 + (6.0 * s) * c3) * (1.0 / (h * h))  # as tick.reference_acceleration


def _clip(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """np.clip without its Python-level overhead (the 500 Hz loop calls this a lot)."""
    return np.minimum(np.maximum(x, lo), hi)


def _vector(
    value: np.ndarray | Sequence[float], n: int, what: str, *, allow_inf: bool = False
) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.shape != (n,):
        raise ShapeMismatchError(f"{what} must have shape ({n},), got {arr.shape}")
    if np.any(np.isnan(arr)) or (not allow_inf and not np.all(np.isfinite(arr))):
        raise InvalidReferenceError(f"{what} has non-finite entries: {arr.tolist()}")
    return arr

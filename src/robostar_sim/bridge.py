"""`G1Bridge`: the controller interface of the simulator, driving a real G1 and two Wuji hands.

Same input as :class:`robostar_sim.sim.G1Sim` (timestamped joint references, by name), same
follower (:class:`robostar_sim.controller.JointReferenceFollower`), but the PD law runs on the
robot's motor drivers: every 500 Hz step the bridge sends a `unitree_hg` `LowCmd_` (q*, dq*, kp,
kd, tau per motor; the drivers apply tau + kp (q* - q) + kd (dq* - dq)) on

* `rt/arm_sdk` (default): an overlay on the upper body (waist + arms) while Unitree's own
  controller keeps balance; the blend weight in `motor_cmd[29].q` ramps 0 -> 1 on start and back
  to 0 on release / e-stop, so control is handed over smoothly both ways;
* `rt/lowcmd` (a robot on a gantry): every motor; joints the references never name (legs) are
  held at the pose measured when the bridge started.

The hands get `sensor_msgs/JointState`-shaped commands (names `finger{1..5}_joint{1..4}`,
positions [rad]) through a `hand_sink` callback at `hand_rate_hz` — the ROS node publishes them on
`/{hand}/joint_commands` for the Wuji driver.

Safety:

* dry-run unless `armed`: commands are computed (and returned) but never written;
* nothing is sent before the first `rt/lowstate`: the follower starts by holding the *measured*
  pose, gains / blend weight ramp in over `ramp_in_s`, and the first reference of a sentence is
  reached by the follower's velocity-limited ramp;
* every command is clamped: joint limits and velocity limits (follower), and torque: q* is
  pulled towards the measured q so that |kp (q* - q) + kd (dq* - dq) + tau| <= the torque limit;
* stale references: the follower holds, then ramps the stiffness to a damped stop; on
  `rt/arm_sdk` the blend weight fades to 0 meanwhile (Unitree's controller takes the arms back
  after the stop) and blends in again with the next sentence's ramp-in;
* stale state (no valid `rt/lowstate` for `state_timeout_s`) or :meth:`G1Bridge.estop`: latched
  e-stop, damping only (kp = 0, kd > 0); on `rt/arm_sdk` the blend weight also ramps to 0 (the
  robot's own controller takes the arms back); hand commands stop (the Wuji driver holds its last
  target). :meth:`G1Bridge.reset_estop` clears it.
* each `LowCmd_` echoes `mode_machine` from the latest `LowState_` and carries the right CRC (the
  robot silently ignores anything else); a `LowState_` with a wrong CRC is discarded.
"""

from __future__ import annotations

import enum
import re
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from robostar_sim.controller import FollowerConfig, FollowerState, JointReferenceFollower
from robostar_sim.exceptions import BridgeError
from robostar_sim.g1_motors import ARM_SDK_JOINTS, ARM_SDK_WEIGHT_SLOT, G1_MOTOR_NAMES, motor_index
from robostar_sim.robot_interface import JointStateSample
from robostar_sim.unitree_hg import LowCmd_, LowState_, lowcmd_crc, lowstate_crc
from robostar_sim.vendor import WAIST_LOCKED_INVALID, describe_motor_error, vendor_gains

WUJI_JOINTS = tuple(f"finger{f}_joint{j}" for f in range(1, 6) for j in range(1, 5))

__all__ = ["MODES", "BridgeConfig", "BridgeState", "BridgeStep", "G1Bridge", "HandSink"]

MODES = ("arm_sdk", "lowcmd")
_HAND_RE = re.compile(r"^(left|right)_(finger\d_joint\d)$")

HandSink = Callable[[str, list[str], np.ndarray], None]  # (side, names, positions [rad])


class BridgeState(enum.Enum):
    """Bridge life cycle."""

    WAITING_FOR_STATE = "waiting_for_state"  # no LowState_ yet: nothing is sent
    RUNNING = "running"
    ESTOP = "estop"  # latched: damping only


@dataclass(frozen=True)
class BridgeConfig:
    """Options of :class:`G1Bridge`.

    Attributes:
        mode: "arm_sdk" (upper-body overlay, default) or "lowcmd" (all motors, gantry).
        armed: Write commands; False = dry run (computed, never sent).
        state_timeout_s: E-stop when no valid LowState_ arrived for this long [s].
        ramp_in_s: Duration of the blend-weight (arm_sdk) or gain (lowcmd) ramp at start and of
            the blend-weight ramp-out on e-stop / release [s].
        kp_scale: Multiplier on the per-group default stiffness gains.
        kd_scale: Multiplier on the per-group default damping gains.
        estop_kd_scale: Damping in e-stop, as a multiple of the default kd.
        hand_rate_hz: Rate of the hand commands [Hz] (the Wuji driver runs at 1 kHz; the reference
            stream is far slower).
        control_rate_hz: Step rate the caller runs :meth:`G1Bridge.step` at [Hz].
        verify_state_crc: Drop `LowState_` samples whose CRC is wrong. The robot fills it (the
            Unitree SDK defines the same CRC for `LowState_`); if a robot's firmware did not, the
            bridge would wait forever with `rejected_states` climbing — then turn this off.
        waist_locked: A G1 whose waist roll / pitch are locked: those two motors are left out of
            every command (Unitree marks them invalid on that variant, :mod:`robostar_sim.vendor`).
        motor_temperature_limit_c: E-stop when a commanded motor reports a temperature at or
            above this [°C] (a project choice: Unitree publishes no user threshold; the drivers'
            own overheating bits are in ``motor_error_mask``).
        motor_error_mask: E-stop when a commanded motor's ``motorstate`` error code has any of
            these bits set (default: every bit).
        follower: Reference-following options (timeouts, ramps).
    """

    mode: str = "arm_sdk"
    armed: bool = False
    state_timeout_s: float = 0.1
    ramp_in_s: float = 2.0
    kp_scale: float = 1.0
    kd_scale: float = 1.0
    estop_kd_scale: float = 1.0
    hand_rate_hz: float = 100.0
    control_rate_hz: float = 500.0
    verify_state_crc: bool = True
    waist_locked: bool = False
    motor_temperature_limit_c: float = 80.0
    motor_error_mask: int = 0xFFFFFFFF
    follower: FollowerConfig = field(default_factory=FollowerConfig)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise BridgeError(f"mode must be one of {MODES}, got {self.mode!r}")
        for name in ("state_timeout_s", "ramp_in_s", "hand_rate_hz", "control_rate_hz"):
            if not getattr(self, name) > 0:
                raise BridgeError(f"BridgeConfig.{name} must be > 0, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class BridgeStep:
    """What one :meth:`G1Bridge.step` produced.

    Attributes:
        lowcmd: The command of this step (None while waiting for the first state).
        hands: side -> (names, positions [rad]) when hand commands were due this step.
        sent: Whether anything was written (False in dry run).
        state: Bridge state after the step.
        follower_state: Follower state after the step.
    """

    lowcmd: LowCmd_ | None
    hands: dict[str, tuple[list[str], np.ndarray]]
    sent: bool
    state: BridgeState
    follower_state: FollowerState


class G1Bridge:
    """Drives a G1 (Unitree low-level DDS) and Wuji hands from a joint-reference stream.

    Args:
        names: Controlled joints: G1 body joints (waist/arms; legs too in lowcmd mode) and hand
            joints `{side}_finger{f}_joint{j}`.
        lower: Lower joint limits [rad], shape (n,).
        upper: Upper joint limits [rad], shape (n,).
        torque_limit: Torque limits [N·m], shape (n,) (hand entries unused: the hand driver
            limits its own torque).
        config: Mode, arming, timeouts, gains.
        max_velocity: Velocity limits [rad/s], shape (n,); default: the ``command_velocity``
            column of the joint-limit table (:mod:`robostar_core.robot`).
        write_lowcmd: Called with every command when armed (e.g. a DDS writer's `write`).
        hand_sink: Called with (side, names, positions) for hand commands when armed.
        gravity: Optional feed-forward: measured body-joint positions (in `body_names` order)
            [rad] -> gravity torques [N·m] (e.g. :meth:`robostar_sim.model.GravityModel.torque`),
            sent as `tau` (inside the torque clamp). Not used in e-stop (damping only).

    Thread safety: :meth:`add_reference`, :meth:`on_hand_state` and :meth:`estop` may be called
    from other threads than :meth:`step` / :meth:`on_lowstate`.
    """

    def __init__(
        self,
        names: Sequence[str],
        lower: np.ndarray,
        upper: np.ndarray,
        torque_limit: np.ndarray,
        *,
        config: BridgeConfig | None = None,
        max_velocity: np.ndarray | None = None,
        write_lowcmd: Callable[[LowCmd_], object] | None = None,
        hand_sink: HandSink | None = None,
        gravity: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        self.config = config or BridgeConfig()
        self._gravity = gravity
        self.names = tuple(names)
        allowed = ARM_SDK_JOINTS if self.config.mode == "arm_sdk" else G1_MOTOR_NAMES
        if self.config.waist_locked:
            allowed = tuple(n for n in allowed if n not in WAIST_LOCKED_INVALID)
        body, hands = [], []
        for i, name in enumerate(self.names):
            if _HAND_RE.match(name):
                hands.append(i)
            elif name in allowed:
                body.append(i)
            else:
                raise BridgeError(
                    f"joint {name!r} cannot be driven in {self.config.mode} mode"
                    f"{' on a waist-locked G1' if self.config.waist_locked else ''} "
                    f"(body joints allowed: {', '.join(allowed)}; hands: side_fingerF_jointJ)"
                )
        # a Wuji driver sets every joint a command does not name to 0: a hand is driven with all
        # 20 joints or not at all
        self._hand_sides: dict[str, np.ndarray] = {}
        for side in ("left", "right"):
            idx = [i for i in hands if self.names[i].startswith(side + "_")]
            if idx and len(idx) != len(WUJI_JOINTS):
                raise BridgeError(
                    f"the {side} hand has {len(idx)} of its {len(WUJI_JOINTS)} joints; a Wuji "
                    "command must name all of them (the driver zeroes unnamed joints)"
                )
            if idx:
                self._hand_sides[side] = np.array(idx, dtype=np.int64)
        self._index = {name: i for i, name in enumerate(self.names)}
        self._body = np.array(body, dtype=np.int64)
        self.body_names = tuple(self.names[i] for i in body)
        self._hands = np.array(hands, dtype=np.int64)
        self._body_motor = np.array([motor_index(self.names[i]) for i in body], dtype=np.int64)
        self.follower = JointReferenceFollower(
            self.names, lower, upper, max_velocity=max_velocity, config=self.config.follower
        )
        n = len(self.names)
        self.torque_limit = np.asarray(torque_limit, dtype=np.float64).reshape(n)
        body_names = [self.names[i] for i in body]
        kp, kd = vendor_gains(body_names, self.config.mode)
        self._kp = self.config.kp_scale * kp
        self._kd = self.config.kd_scale * kd
        self._tau_lim = self.torque_limit[self._body]
        # lowcmd mode: motors the references never name are held at their first measured pose
        # (on a waist-locked G1 the two locked waist motors are left out of every command)
        named = set(body_names)
        skip = named | (set(WAIST_LOCKED_INVALID) if self.config.waist_locked else set())
        self._hold_motors = (
            np.array([i for i, m in enumerate(G1_MOTOR_NAMES) if m not in skip], dtype=np.int64)
            if self.config.mode == "lowcmd"
            else np.zeros(0, dtype=np.int64)
        )
        hold_names = [G1_MOTOR_NAMES[i] for i in self._hold_motors]
        hold_kp, hold_kd = vendor_gains(hold_names, "lowcmd")
        self._hold_kp = self.config.kp_scale * hold_kp
        self._hold_kd = self.config.kd_scale * hold_kd
        self._hold_q: np.ndarray | None = None
        # every motor the bridge commands is watched for error codes and temperature
        self._watched = np.unique(np.concatenate([self._body_motor, self._hold_motors]))

        self._write = write_lowcmd
        self._hand_sink = hand_sink
        self._lock = threading.Lock()
        self._state = BridgeState.WAITING_FOR_STATE
        self._q = np.zeros(n)  # measured positions [rad]
        self._dq = np.zeros(n)  # measured velocities [rad/s]
        self._tau_est = np.zeros(n)
        self._motor_q = np.zeros(len(G1_MOTOR_NAMES))
        self._hand_measured = np.zeros(n, dtype=bool)
        self._hand_ready = dict.fromkeys(self._hand_sides, False)  # full state arrived per side
        self._mode_machine: int | None = None
        self._last_state_t: float | None = None
        self._t_start: float | None = None
        self._t_estop: float | None = None
        self._weight_at_estop = 0.0
        self._weight = 0.0
        self._t_prev: float | None = None  # time of the previous running step [s]
        self._step_count = 0
        self._hand_every = max(1, round(self.config.control_rate_hz / self.config.hand_rate_hz))
        self.rejected_states = 0  # LowState_ samples discarded for a wrong CRC
        self.estop_reason: str | None = None
        self.sent_commands = 0

    # ----------------------------------------------------------------- inputs
    @property
    def state(self) -> BridgeState:
        """Bridge state."""
        return self._state

    @property
    def has_state(self) -> bool:
        """Whether a valid `LowState_` has arrived (measured joint states are meaningful)."""
        return self._last_state_t is not None

    @property
    def mode_machine(self) -> int | None:
        """`mode_machine` of the latest valid LowState_ (echoed in every command)."""
        return self._mode_machine

    def add_reference(
        self,
        stamp: float,
        names: Sequence[str],
        positions: Sequence[float] | np.ndarray,
        velocities: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        """Queue a joint reference (see :meth:`JointReferenceFollower.add_reference`)."""
        with self._lock:
            self.follower.add_reference(stamp, names, positions, velocities)

    def set_outputs(
        self,
        *,
        write_lowcmd: Callable[[LowCmd_], object] | None = None,
        hand_sink: HandSink | None = None,
    ) -> None:
        """Set where armed commands go (a DDS writer's `write`, a ROS publisher callback)."""
        with self._lock:
            self._write = write_lowcmd
            self._hand_sink = hand_sink

    def on_lowstate(self, msg: LowState_, now: float) -> bool:
        """Take a `LowState_` received at `now` [s]; returns False (and drops it) on a bad CRC."""
        if self.config.verify_state_crc and msg.crc != lowstate_crc(msg):
            self.rejected_states += 1
            return False
        motors = msg.motor_state
        with self._lock:
            for k, i in enumerate(self._body):
                m = motors[self._body_motor[k]]
                self._q[i], self._dq[i], self._tau_est[i] = m.q, m.dq, m.tau_est
            for j in range(len(G1_MOTOR_NAMES)):
                self._motor_q[j] = motors[j].q
            self._mode_machine = int(msg.mode_machine)
            self._last_state_t = now
            fault = self._motor_fault(motors)
            if fault is not None:
                self._enter_estop(now, fault)
        return True

    def _motor_fault(self, motors) -> str | None:
        """A description of the first fault of a commanded motor, or None (see the config)."""
        cfg = self.config
        for j in self._watched:
            m = motors[j]
            code = int(m.motorstate) & cfg.motor_error_mask
            if code:
                return (
                    f"motor {G1_MOTOR_NAMES[j]} reports error {code:#x} "
                    f"({describe_motor_error(code)})"
                )
            temp = max(int(t) for t in m.temperature)
            if temp >= cfg.motor_temperature_limit_c:
                return (
                    f"motor {G1_MOTOR_NAMES[j]} at {temp} °C "
                    f"(limit {cfg.motor_temperature_limit_c:g} °C)"
                )
        return None

    def on_hand_state(
        self, side: str, names: Sequence[str], positions: Sequence[float] | np.ndarray
    ) -> None:
        """Measured hand joints (Wuji driver `joint_states`; names with or without the side)."""
        with self._lock:
            for name, q in zip(names, positions, strict=True):
                full = name if name.startswith(f"{side}_") else f"{side}_{name}"
                i = self._index.get(full)
                if i is not None and np.isfinite(q):
                    self._q[i] = float(q)
                    self._hand_measured[i] = True
            idx = self._hand_sides.get(side)
            if idx is not None and not self._hand_ready[side] and self._hand_measured[idx].all():
                # the hand's first full state: its commands start where it is (the Wuji driver
                # starts with its target at the measured position)
                self._hand_ready[side] = True
                self.follower.seed(idx, self._q[idx])

    def estop(self, reason: str = "requested") -> None:
        """Latch the e-stop (damping only) until :meth:`reset_estop`."""
        with self._lock:
            self._enter_estop(self._last_state_t or 0.0, reason)

    def reset_estop(self) -> None:
        """Leave the e-stop: restart from the measured pose (blend/gain ramp, fresh follower)."""
        with self._lock:
            cfg = self.follower.config
            self.follower = JointReferenceFollower(
                self.names,
                self.follower.lower,
                self.follower.upper,
                max_velocity=self.follower.max_velocity,
                config=cfg,
            )
            self._state = BridgeState.WAITING_FOR_STATE
            self._t_start = None
            self._t_estop = None
            self._weight = 0.0
            self._t_prev = None
            self.estop_reason = None

    def hand_ready(self, side: str) -> bool:
        """Whether the ``side`` hand's full measured state has arrived (its commands may go)."""
        return self._hand_ready.get(side, False)

    def joint_state(self) -> JointStateSample:
        """The measured joint state: positions [rad], velocities [rad/s], torque estimates
        [N·m], stamped with the time the latest ``LowState_`` arrived (0 before any).

        Hand joints appear once their hand's state has arrived (nothing is reported that was
        not measured).
        """
        with self._lock:
            keep = np.ones(len(self.names), dtype=bool)
            for side, idx in self._hand_sides.items():
                keep[idx] = self._hand_ready[side]
            names = tuple(n for n, k in zip(self.names, keep, strict=True) if k)
            return JointStateSample(
                stamp=float(self._last_state_t or 0.0),
                names=names,
                position=self._q[keep].copy(),
                velocity=self._dq[keep].copy(),
                effort=self._tau_est[keep].copy(),
            )

    # ------------------------------------------------------------------- step
    def step(self, now: float) -> BridgeStep:
        """One control step at time `now` [s]: build, clamp, sign and (if armed) send commands."""
        with self._lock:
            if self._last_state_t is None:  # never heard from the robot: send nothing
                return BridgeStep(None, {}, False, self._state, self.follower.state)
            if self._state is BridgeState.WAITING_FOR_STATE:
                self._state = BridgeState.RUNNING
                self._t_start = now
                self._hold_q = self._motor_q[self._hold_motors].copy()
            if (
                self._state is BridgeState.RUNNING
                and now - self._last_state_t > self.config.state_timeout_s
            ):
                silent = now - self._last_state_t
                self._enter_estop(now, f"no valid rt/lowstate for {silent:.3f} s")
            self._step_count += 1
            if self._state is BridgeState.ESTOP:
                cmd = self._estop_command(now)
                hands: dict[str, tuple[list[str], np.ndarray]] = {}
                follower_state = self.follower.state
            else:
                cmd, hands, follower_state = self._running_command(now)
            cmd.mode_pr = 0
            cmd.mode_machine = self._mode_machine or 0
            cmd.crc = lowcmd_crc(cmd)
            sent = False
            if self.config.armed:
                if self._write is not None:
                    self._write(cmd)
                    self.sent_commands += 1
                    sent = True
                if self._hand_sink is not None:
                    for side, (hnames, hq) in hands.items():
                        self._hand_sink(side, hnames, hq)
                    sent = sent or bool(hands)
            return BridgeStep(cmd, hands, sent, self._state, follower_state)

    # ---------------------------------------------------------------- helpers
    def _enter_estop(self, now: float, reason: str) -> None:
        if self._state is not BridgeState.ESTOP:
            self.estop_reason = reason
            self._state = BridgeState.ESTOP
            self._t_estop = now
            self._weight_at_estop = self._weight

    def _ramp(self, now: float) -> float:
        assert self._t_start is not None
        return float(np.clip((now - self._t_start) / self.config.ramp_in_s, 0.0, 1.0))

    def _running_command(
        self, now: float
    ) -> tuple[LowCmd_, dict[str, tuple[list[str], np.ndarray]], FollowerState]:
        fc = self.follower.update(now, self._q)
        ramp = self._ramp(now)
        gain_ramp = ramp if self.config.mode == "lowcmd" else 1.0
        b = self._body
        kp = self._kp * fc.kp_scale * gain_ramp
        kd = self._kd * fc.kd_scale
        q_des, dq_des = fc.q[b], fc.dq[b]
        tau_ff = np.zeros(len(b))
        if self._gravity is not None:
            tau_ff = np.clip(self._gravity(self._q[b]) * gain_ramp, -self._tau_lim, self._tau_lim)
        q_des = self._torque_clamp(
            q_des, dq_des, self._q[b], self._dq[b], kp, kd, self._tau_lim - np.abs(tau_ff)
        )

        cmd = LowCmd_()  # a fresh message per step: callers may keep the ones they got
        for k, motor in enumerate(self._body_motor):
            m = cmd.motor_cmd[motor]
            m.mode, m.q, m.dq = 1, float(q_des[k]), float(dq_des[k])
            m.kp, m.kd, m.tau = float(kp[k]), float(kd[k]), float(tau_ff[k])
        if self._hold_q is not None:
            for k, motor in enumerate(self._hold_motors):
                m = cmd.motor_cmd[motor]
                m.mode, m.q = 1, float(self._hold_q[k])
                m.kp, m.kd = float(self._hold_kp[k] * gain_ramp), float(self._hold_kd[k])
        if self.config.mode == "arm_sdk":
            # towards 1 while following, towards 0 once the follower stops: after a damped stop
            # Unitree's own controller takes the arms back; the next sentence blends back in
            stopping = fc.state in (FollowerState.STOPPING, FollowerState.STOPPED)
            target = 0.0 if stopping else 1.0
            dt = 0.0 if self._t_prev is None else max(0.0, now - self._t_prev)
            rate = dt / self.config.ramp_in_s
            self._weight = float(np.clip(target, self._weight - rate, self._weight + rate))
            cmd.motor_cmd[ARM_SDK_WEIGHT_SLOT].q = self._weight
        self._t_prev = now

        hands: dict[str, tuple[list[str], np.ndarray]] = {}
        if self._step_count % self._hand_every == 0:
            for side, idx in self._hand_sides.items():
                if not self._hand_ready[side]:  # never command a hand before its state arrived
                    continue
                short = [self.names[i][len(side) + 1 :] for i in idx]
                hands[side] = (short, fc.q[idx].copy())
        return cmd, hands, fc.state

    def _estop_command(self, now: float) -> LowCmd_:
        cmd = LowCmd_()  # a fresh message per step: callers may keep the ones they got
        b = self._body
        kd = self._kd * self.config.estop_kd_scale
        for k, motor in enumerate(self._body_motor):
            m = cmd.motor_cmd[motor]
            m.mode, m.q, m.dq, m.kp, m.kd = 1, float(self._q[b[k]]), 0.0, 0.0, float(kd[k])
        for k, motor in enumerate(self._hold_motors):
            m = cmd.motor_cmd[motor]
            m.mode, m.q, m.kp, m.kd = 1, float(self._motor_q[motor]), 0.0, float(self._hold_kd[k])
        if self.config.mode == "arm_sdk":
            assert self._t_estop is not None
            fade = 1.0 - (now - self._t_estop) / self.config.ramp_in_s
            self._weight = float(np.clip(self._weight_at_estop * fade, 0.0, 1.0))
            cmd.motor_cmd[ARM_SDK_WEIGHT_SLOT].q = self._weight
        return cmd

    @staticmethod
    def _torque_clamp(
        q_des: np.ndarray,
        dq_des: np.ndarray,
        q: np.ndarray,
        dq: np.ndarray,
        kp: np.ndarray,
        kd: np.ndarray,
        tau_lim: np.ndarray,
    ) -> np.ndarray:
        """Pull q* towards q so that the drivers' predicted PD torque stays inside `tau_lim`.

        The prediction uses the latest measured q, dq; when the damping term alone exceeds the
        limit, q* is moved to cancel the excess, so the total stays at the limit.
        """
        damping = kd * (dq_des - dq)
        tau = kp * (q_des - q) + damping
        over = np.abs(tau) > tau_lim
        if not np.any(over):
            return q_des
        target = np.clip(tau, -tau_lim, tau_lim) - damping
        safe_kp = np.where(kp > 0, kp, 1.0)
        return np.where(over & (kp > 0), q + target / safe_kp, q_des)

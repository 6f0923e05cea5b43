"""`G1Sim`: the G1 + hands in MuJoCo under torque-PD control at 500 Hz, following joint references.

The simulator is the stand-in for the real robot behind the same controller interface as the
hardware bridge (:mod:`robostar_sim.bridge`): references go in by joint name through
:meth:`G1Sim.add_reference`, :meth:`G1Sim.step` runs one 500 Hz control period, and
:meth:`G1Sim.joint_state` returns the measured joint state. Time is simulation time [s].
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from robostar_core.robot import limit_vector
from robostar_sim import tick
from robostar_sim.controller import (
    FollowerConfig,
    FollowerState,
    JointReferenceFollower,
    TorquePD,
    segment_acceleration,
)
from robostar_sim.exceptions import ConfigError, InvalidReferenceError, ShapeMismatchError
from robostar_sim.joints import group_of
from robostar_sim.metrics import ExecutionMetrics, execution_metrics
from robostar_sim.model import SimModel, SimModelConfig, build_sim_model
from robostar_sim.robot_interface import JointStateSample

__all__ = ["G1Sim", "JointStateSample", "SimConfig", "TrackingResult"]


@dataclass(frozen=True)
class SimConfig:
    """Options of :class:`G1Sim`.

    Attributes:
        control_rate_hz: Rate of the follower + PD loop [Hz]; the physics step must divide the
            control period.
        kp_scale: Multiplier on every default stiffness gain.
        kd_scale: Multiplier on every default damping gain.
        gravity_compensation: Add MuJoCo's bias force (gravity + Coriolis, `qfrc_bias`, computed at
            the current state by `mj_step1`) as feed-forward torque, inside the torque limits.
        acceleration_feedforward: Also add the rest of the reference's inverse dynamics: the
            inertial torque ``M(q) · q̈*`` (the joint-space mass matrix, armature included, times
            the second derivative of the interpolated reference; `mj_mulM`) and the model's
            passive joint damping at the desired velocity, ``D · q̇*``, so the PD corrects only
            what the model gets wrong (computed-torque control). Without it the arms lag their
            references by ~1 cm whenever they accelerate, and hands whose references pass 1 cm
            apart collide in the simulation.
        motor_speed_limit: Give the hands' finger motors a torque-speed envelope that reaches
            zero torque at the joint-limit table's vendor ``velocity`` (:class:`TorquePD`; the
            DC-motor model of Isaac Lab's ``isaaclab.actuators.DCMotor``): a finger cannot outrun
            its rating on its own torque, as a real one cannot (contacts and the links' coupling
            still can push it past). Not the G1 joints: Isaac Lab's own G1 configurations use
            plain (implicit) PD actuators, the signing arms stay under 0.7 of their URDF velocity
            limits, and an envelope at those limits halved the 5 N·m wrist motors' torque at
            10 rad/s (4-5 deg of lag in fast passes, enough for the hands to meet).
        speed_guard: The finger servos' speed guard, as a fraction of each finger joint's vendor
            ``velocity`` (0 = off): above it a finger's servo may only brake, with
            ``speed_guard_gain`` x I / T times the overspeed (I the joint's inertia, the mass
            matrix's diagonal at the model's reference pose, armature included; T the control
            period), as far as the torque limit allows. A project choice standing in for the
            speed limit of a servo's own loop (the Wuji firmware's is not public): the envelope
            above leaves a finger free to drift past its rating when the wrist's motion or a
            contact with the other fingers drives it (up to 1.18x on the streamed test
            sentences, `scripts/bench_sim.py --what speeds --generator default`), the guard
            brakes it back within a control period. 0.9 sits above the references' own limit
            (``command_velocity``, 0.8), so a finger tracking its reference never meets it.
        speed_guard_gain: Gain of the guard as a fraction of the one that removes an
            overspeed in one control period (1: dead-beat on the joint's own inertia; above 1
            the explicit loop would overshoot into braking, at 2 it rings).
        model: How the MJCF is turned into the simulation model.
        follower: Reference-following options (timeouts, ramps).
        compiled_tick: Run TRACKING periods through the compiled tick of :mod:`robostar_sim.tick`
            (same arithmetic as the numpy follower + PD, bit-identical torques; needs numba,
            else ignored). False: always the numpy path.
    """

    control_rate_hz: float = 500.0
    kp_scale: float = 1.0
    kd_scale: float = 1.0
    gravity_compensation: bool = True
    acceleration_feedforward: bool = True
    motor_speed_limit: bool = True
    speed_guard: float = 0.9
    speed_guard_gain: float = 1.0
    model: SimModelConfig = field(default_factory=SimModelConfig)
    follower: FollowerConfig = field(default_factory=FollowerConfig)
    compiled_tick: bool = True

    def __post_init__(self) -> None:
        if not 0.0 <= self.speed_guard <= 1.0:
            raise ConfigError(f"speed_guard must be in [0, 1], got {self.speed_guard!r}")
        if not 0.0 <= self.speed_guard_gain <= 1.0:
            raise ConfigError(f"speed_guard_gain must be in [0, 1], got {self.speed_guard_gain!r}")


@dataclass(frozen=True)
class TrackingResult:
    """A reference trajectory and what the simulator executed at the same frame times.

    Attributes:
        names: Joint names of the columns.
        reference: Commanded positions [rad], shape (T, n) (after joint-limit clamping).
        executed: Simulated positions at the frame times [rad], shape (T, n).
        fps: Frame rate [Hz].
        max_torque_ratio: Largest |tau| / torque limit seen during the run (<= 1 by construction).
    """

    names: tuple[str, ...]
    reference: np.ndarray
    executed: np.ndarray
    fps: float
    max_torque_ratio: float


class G1Sim:
    """MuJoCo torque-PD simulation of the robot, following a joint-reference stream.

    Args:
        source: Robot MJCF path, or an `mujoco.MjSpec` (edited), or an already built `SimModel`.
        config: Control, gain, gravity-compensation, model and follower options.
        initial_positions: Joint name -> start position [rad]; unnamed joints start at 0 (clamped
            into their limits).
    """

    def __init__(
        self,
        source: str | Path | mujoco.MjSpec | SimModel,
        *,
        config: SimConfig | None = None,
        initial_positions: Mapping[str, float] | None = None,
    ) -> None:
        self.config = config or SimConfig()
        self.sim_model = (
            source
            if isinstance(source, SimModel)
            else build_sim_model(source, config=self.config.model)
        )
        self.model = self.sim_model.model
        self.data = mujoco.MjData(self.model)
        period = 1.0 / self.config.control_rate_hz
        substeps = period / self.model.opt.timestep
        if abs(substeps - round(substeps)) > 1e-6 or round(substeps) < 1:
            raise ConfigError(
                f"control period {period} s is not a multiple of the physics step "
                f"{self.model.opt.timestep} s"
            )
        self.substeps = round(substeps)
        self.control_period = period
        sm = self.sim_model
        self.pd = TorquePD.from_names(
            sm.names,
            sm.torque_limit,
            kp_scale=self.config.kp_scale,
            kd_scale=self.config.kd_scale,
            speed_limit=_finger_speed_limits(sm.names) if self.config.motor_speed_limit else None,
            **self._speed_guard(),
        )
        # contiguous joints (the usual fixed-base case): slices are views, no fancy-index copies
        self._qadr = _as_slice(sm.qpos_adr)
        self._dadr = _as_slice(sm.dof_adr)
        self._tau = np.zeros(len(sm.names))
        self._zero_tau = np.zeros(len(sm.names))
        self._inv_torque_limit = 1.0 / self.pd.torque_limit
        self._qacc = np.zeros(self.model.nv)  # reference acceleration on every dof [rad/s²]
        self._m_qacc = np.zeros(self.model.nv)  # M · qacc [N·m]
        self._use_tick = self.config.compiled_tick and tick.AVAILABLE
        self._feedforward = self.config.acceleration_feedforward
        # passive joint damping of the model, compensated at q̇* (zeros: none)
        self._d_ff = (
            self.model.dof_damping[sm.dof_adr].copy()
            if self._feedforward
            else np.zeros(len(sm.names))
        )
        if self._use_tick:
            tick.warm_up(len(sm.names))  # not in the first tracking period of a real-time loop
        self.max_torque_ratio = 0.0
        self.reset(initial_positions)

    # ----------------------------------------------------------------- access
    @property
    def names(self) -> tuple[str, ...]:
        """Actuated joint names, in the order of every vector."""
        return self.sim_model.names

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    @property
    def state(self) -> FollowerState:
        """State of the reference follower."""
        return self.follower.state

    def reset(self, positions: Mapping[str, float] | None = None) -> None:
        """Reset time to 0, velocities to 0, joints to `positions` (others 0), fresh follower."""
        mujoco.mj_resetData(self.model, self.data)
        sm = self.sim_model
        q = np.clip(np.zeros(len(sm.names)), sm.lower, sm.upper)
        for name, value in (positions or {}).items():
            if not np.isfinite(value):
                raise InvalidReferenceError(f"initial position of {name!r} is {value!r}")
            i = sm.index(name)
            q[i] = np.clip(value, sm.lower[i], sm.upper[i])
        self.data.qpos[self._qadr] = q
        mujoco.mj_forward(self.model, self.data)
        self.follower = JointReferenceFollower(
            sm.names, sm.lower, sm.upper, config=self.config.follower
        )
        self._tau[:] = 0.0
        self.max_torque_ratio = 0.0

    # ------------------------------------------------------------------ loop
    def add_reference(
        self,
        stamp: float,
        names: Sequence[str],
        positions: Sequence[float] | np.ndarray,
        velocities: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        """Queue a joint reference (see :meth:`JointReferenceFollower.add_reference`)."""
        self.follower.add_reference(stamp, names, positions, velocities)

    def step(self, now: float | None = None) -> None:
        """Advance one control period: follower, torque PD, `substeps` physics steps.

        Args:
            now: Time on the clock of the reference stamps [s] (e.g. ROS time when the simulator
                runs in real time behind a node); default: simulation time.
        """
        m, d = self.model, self.data
        for k in range(self.substeps):
            mujoco.mj_step1(m, d)  # positions/velocities-dependent terms at the current state
            if k == 0:
                t = d.time if now is None else now
                q = d.qpos[self._qadr]
                dq = d.qvel[self._dadr]
                tau_ff = d.qfrc_bias[self._dadr] if self.config.gravity_compensation else None
                ratio = self._compiled_tick(t, q, dq, tau_ff) if self._use_tick else -1.0
                if ratio < 0:  # not plainly tracking (or no numba): the numpy path
                    cmd = self.follower.update(t, q)
                    if cmd.ddq is not None and self._feedforward:
                        tau_ff = self._inertial(cmd.ddq, tau_ff)
                    self._tau = self.pd.compute(
                        q,
                        dq,
                        cmd.q,
                        cmd.dq,
                        kp_scale=cmd.kp_scale,
                        kd_scale=cmd.kd_scale,
                        tau_ff=tau_ff,
                        d_ff=self._d_ff if self._feedforward else None,
                    )
                    ratio = float((np.abs(self._tau) * self._inv_torque_limit).max())
                d.ctrl[:] = self._tau
                if ratio > self.max_torque_ratio:
                    self.max_torque_ratio = ratio
            mujoco.mj_step2(m, d)

    def _compiled_tick(
        self, now: float, q: np.ndarray, dq: np.ndarray, tau_ff: np.ndarray | None
    ) -> float:
        """Follower + PD of one TRACKING period in one compiled call (:mod:`robostar_sim.tick`):
        writes `self._tau` and returns the torque ratio, or -1 when `update` must run instead."""
        segment = self.follower.tracking_segment(now)
        if segment is None:
            return -1.0
        s, h, (c0, c1, c2, c3), limit_step, step_hi, q_cmd = segment
        f, pd = self.follower, self.pd
        if self._feedforward:
            if isinstance(self._dadr, slice):  # write q̈* straight into the dof vector
                tick.reference_acceleration(s, h, c2, c3, self._qacc[self._dadr])
                tau_ff = self._inertial(None, tau_ff)
            else:
                tau_ff = self._inertial(segment_acceleration(s, h, segment[2]), tau_ff)
        return tick.tracking_tick(
            s, h, c0, c1, c2, c3, limit_step, step_hi, q_cmd, f.lower, f.upper, f.max_velocity,
            q, dq, self._zero_tau if tau_ff is None else tau_ff, self._d_ff, pd.kp, pd.kd,
            pd.torque_limit,
            self._inv_torque_limit, pd.inv_speed, pd.guard_speed, pd.guard_gain, self._tau,
        )  # fmt: skip

    def _speed_guard(self) -> dict[str, np.ndarray | None]:
        """TorquePD's speed-guard arguments: the finger joints at ``speed_guard`` of their vendor
        velocity, gain ``speed_guard_gain`` x I / T (I the joint's diagonal of the mass matrix
        at the model's reference pose, armature included; T the control period): 1 removes an
        overspeed in one period where the torque limit allows."""
        cfg, sm = self.config, self.sim_model
        if cfg.speed_guard <= 0 or cfg.speed_guard_gain <= 0:
            return {"guard_speed": None, "guard_gain": None}
        limit = _finger_speed_limits(sm.names)
        fingers = np.isfinite(limit)
        d = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, d)
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, d, full)
        inertia = np.diag(full)[sm.dof_adr]
        gain = np.where(fingers, cfg.speed_guard_gain * inertia / self.control_period, 0.0)
        return {"guard_speed": np.where(fingers, cfg.speed_guard * limit, 0.0), "guard_gain": gain}

    def _inertial(self, ddq: np.ndarray | None, tau_ff: np.ndarray | None) -> np.ndarray:
        """``tau_ff + M(q) · ddq`` on the actuated joints [N·m] (M from the current `mj_step1`;
        ddq None: already in the dof vector)."""
        if ddq is not None:
            self._qacc[self._dadr] = ddq
        mujoco.mj_mulM(self.model, self.data, self._m_qacc, self._qacc)
        inertial = self._m_qacc[self._dadr]
        return inertial if tau_ff is None else tau_ff + inertial

    def run(self, duration: float) -> None:
        """Run control periods for `duration` [s] of simulation time."""
        for _ in range(round(duration / self.control_period)):
            self.step()

    def joint_state(self) -> JointStateSample:
        """Measured joint state now."""
        return JointStateSample(
            stamp=self.time,
            names=self.names,
            position=np.array(self.data.qpos[self._qadr]),
            velocity=np.array(self.data.qvel[self._dadr]),
            effort=self._tau.copy(),
        )

    # ------------------------------------------------------------- offline use
    def track(
        self,
        names: Sequence[str],
        positions: np.ndarray,
        fps: float,
        velocities: np.ndarray | None = None,
    ) -> TrackingResult:
        """Execute a whole reference trajectory from its first frame and record what happened.

        The simulator is reset to the first frame (so no ramp-in is needed), every frame is
        queued with stamp i/fps, and the executed joint positions are read at the frame times.

        Args:
            names: Joint names of the columns (a subset of the robot's joints, any order).
            positions: Reference positions [rad], shape (T, len(names)), T >= 2.
            fps: Frame rate [Hz], > 0.
            velocities: Optional reference velocities [rad/s], same shape.

        Raises:
            ShapeMismatchError, InvalidReferenceError, UnknownJointError: on bad input.
        """
        names = list(names)
        ref = np.asarray(positions, dtype=np.float64)
        if ref.ndim != 2 or ref.shape[1] != len(names) or ref.shape[0] < 2:
            raise ShapeMismatchError(
                f"positions must have shape (T >= 2, {len(names)}), got {ref.shape}"
            )
        if not np.isfinite(fps) or fps <= 0:
            raise InvalidReferenceError(f"fps must be > 0, got {fps!r}")
        if not np.all(np.isfinite(ref)):
            raise InvalidReferenceError("reference trajectory has non-finite entries")
        if velocities is not None:
            velocities = np.asarray(velocities, dtype=np.float64)
            if velocities.shape != ref.shape:
                raise ShapeMismatchError(
                    f"velocities {velocities.shape} must match positions {ref.shape}"
                )
        idx = np.array([self.sim_model.index(n) for n in names])
        sm = self.sim_model
        ref = np.clip(ref, sm.lower[idx], sm.upper[idx])
        self.reset(dict(zip(names, ref[0], strict=True)))
        for i in range(ref.shape[0]):
            vel = None if velocities is None else velocities[i]
            self.add_reference(i / fps, names, ref[i], vel)
        n_frames = ref.shape[0]
        times = np.arange(n_frames) / fps
        play_t: list[float] = []
        play_q: list[np.ndarray] = []
        end = times[-1] + 2 * self.control_period
        track_adr = sm.qpos_adr[idx]
        self.step()  # the ramp-in to the (already reached) first frame ends on the first update
        while True:
            t_play = self.follower.playback_time(self.time)
            if t_play is None:
                raise InvalidReferenceError(f"follower left tracking ({self.follower.state})")
            play_t.append(t_play)
            play_q.append(self.data.qpos[track_adr])  # fancy indexing copies
            if t_play >= end:
                break
            self.step()
        pt = np.asarray(play_t)
        pq = np.asarray(play_q)  # (S, n)
        executed = np.empty_like(ref)
        for j in range(len(names)):
            executed[:, j] = np.interp(times, pt, pq[:, j])
        return TrackingResult(
            names=tuple(names),
            reference=ref,
            executed=executed,
            fps=float(fps),
            max_torque_ratio=self.max_torque_ratio,
        )

    def evaluate(
        self,
        names: Sequence[str],
        positions: np.ndarray,
        fps: float,
        velocities: np.ndarray | None = None,
    ) -> tuple[ExecutionMetrics, TrackingResult]:
        """Execute a reference trajectory (:meth:`track`) and score it (Table 6 execution rows).

        Args:
            names, positions, fps, velocities: As for :meth:`track` (e.g. the fields of a
                retargeted `robostar_retarget` `JointTrajectory`).

        Returns:
            The metrics of this sequence and the tracking result they were computed from.
        """
        result = self.track(names, positions, fps, velocities)
        metrics = execution_metrics(self.sim_model, result.names, result.reference, result.executed)
        return metrics, result


def _finger_speed_limits(names: Sequence[str]) -> np.ndarray:
    """The vendor velocity of each finger joint [rad/s], inf elsewhere (no envelope)."""
    fingers = np.array([group_of(n).startswith("finger") for n in names])
    return np.where(fingers, limit_vector(list(names), "velocity"), np.inf)


def _as_slice(adr: np.ndarray) -> slice | np.ndarray:
    """`adr` as a slice when it is a contiguous increasing run, else unchanged."""
    if len(adr) and np.array_equal(adr, np.arange(adr[0], adr[0] + len(adr))):
        return slice(int(adr[0]), int(adr[0]) + len(adr))
    return adr

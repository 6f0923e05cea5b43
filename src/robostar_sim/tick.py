"""The 500 Hz tracking tick, compiled: follower interpolation + limits + torque PD in one call.

While the follower is plainly TRACKING (the common case, every period of a sentence), one control
period is a fixed chain of element-wise operations on the joint vector. In numpy that chain is
about twenty small array operations, each a Python-level call (~1 µs apiece on the 57-joint
robot), which costs as much as a third of MuJoCo's own step. :func:`tracking_tick` does the same
arithmetic in one numba-compiled loop, in the same order, so its torques are bit-identical to the
numpy path of :class:`~robostar_sim.controller.JointReferenceFollower` +
:class:`~robostar_sim.controller.TorquePD` (``tests/sim/test_tick.py`` checks that on whole runs).

Per joint ``i``, with the segment coefficients ``c0..c3`` of the current reference segment
(cubic Hermite or linear, see ``JointReferenceFollower._segment_coefficients``), the segment
phase ``s`` and length ``h`` [s]:

    q* = c0 + s (c1 + s (c2 + s c3))                       interpolated position [rad]
    dq* = (c1 + s (2 c2 + 3 s c3)) / h                     interpolated velocity [rad/s]
    q* = q_cmd + clip(q* - q_cmd, -step, step)             per-period velocity limit (if dt > 0)
    q* = clip(q*, lower, upper);  q_cmd <- q*              joint limits
    dq* = clip(dq*, -vmax, vmax)
    tau = kp (q* - q) + kd (dq* - dq) + (tau_ff + d_ff dq*)
    tau = clip(tau, max(-tau_max, -tau_max (1 + dq / v_m)), min(tau_max, tau_max (1 - dq / v_m)))

(the last line is the motors' torque-speed envelope, see :class:`~robostar_sim.controller.TorquePD`;
``inv_speed = 1 / v_m``, 0 for a joint without one: then it is the plain torque clip; where
``guard_gain`` k_g > 0, the speed guard at ``guard_speed`` v_g narrows both bounds first:
``hi = max(min(hi, k_g (v_g - dq)), -tau_max)``, ``lo = min(max(lo, -k_g (v_g + dq)), tau_max)``)

and it returns ``max_i |tau_i| / tau_max_i``, or -1 without touching anything when the
measured state is not finite (the numpy path then raises its named error).

Optional: without numba (the ``fast`` extra), :data:`AVAILABLE` is False and the simulator keeps
the numpy path.
"""

from __future__ import annotations

import numpy as np

try:  # pragma: no cover - depends on the environment
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover
    numba = None
    AVAILABLE = False

__all__ = ["AVAILABLE", "reference_acceleration", "tracking_tick", "warm_up"]


def _tracking_tick_py(
    s: float,  # segment phase in [0, 1]
    h: float,  # segment length [s], > 0
    c0: np.ndarray,  # (n,) segment coefficients [rad]
    c1: np.ndarray,
    c2: np.ndarray,
    c3: np.ndarray,
    limit_step: bool,  # dt > 0: apply the per-period velocity limit
    step_hi: np.ndarray,  # (n,) max_velocity * dt [rad]
    q_cmd: np.ndarray,  # (n,) last commanded position [rad]; overwritten with the new one
    lower: np.ndarray,  # (n,) joint limits [rad]
    upper: np.ndarray,
    vmax: np.ndarray,  # (n,) velocity limits [rad/s]
    q: np.ndarray,  # (n,) measured position [rad]
    dq: np.ndarray,  # (n,) measured velocity [rad/s]
    tau_ff: np.ndarray,  # (n,) feed-forward torque [N·m] (zeros for none)
    d_ff: np.ndarray,  # (n,) damping compensated at the desired velocity [N·m·s/rad] (or zeros)
    kp: np.ndarray,  # (n,) [N·m/rad]
    kd: np.ndarray,  # (n,) [N·m·s/rad]
    tau_max: np.ndarray,  # (n,) torque limits [N·m]
    inv_tau_max: np.ndarray,  # (n,) 1 / tau_max
    inv_speed: np.ndarray,  # (n,) 1 / motor speed limit [s/rad], 0 = no torque-speed envelope
    guard_speed: np.ndarray,  # (n,) speed guard [rad/s] (any value where guard_gain is 0)
    guard_gain: np.ndarray,  # (n,) speed guard gain [N·m·s/rad], 0 = no guard
    tau_out: np.ndarray,  # (n,) output torques [N·m]
) -> float:
    n = q_cmd.shape[0]
    for i in range(n):
        if not np.isfinite(q[i]) or not np.isfinite(dq[i]):
            return -1.0  # let the numpy path raise its named error
    ratio = 0.0
    for i in range(n):
        q_des = c0[i] + s * (c1[i] + s * (c2[i] + s * c3[i]))
        dq_des = (c1[i] + s * (2.0 * c2[i] + 3.0 * s * c3[i])) / h
        if limit_step:
            delta = min(max(q_des - q_cmd[i], -step_hi[i]), step_hi[i])
            q_des = q_cmd[i] + delta
        q_des = min(max(q_des, lower[i]), upper[i])
        q_cmd[i] = q_des
        dq_des = min(max(dq_des, -vmax[i]), vmax[i])
        tau = kp[i] * (q_des - q[i]) + kd[i] * (dq_des - dq[i])
        tau = tau + (tau_ff[i] + d_ff[i] * dq_des)
        hi = min(tau_max[i], tau_max[i] * (1.0 - dq[i] * inv_speed[i]))
        lo = max(-tau_max[i], -tau_max[i] * (1.0 + dq[i] * inv_speed[i]))
        if guard_gain[i] > 0.0:
            hi = max(min(hi, guard_gain[i] * (guard_speed[i] - dq[i])), -tau_max[i])
            lo = min(max(lo, -guard_gain[i] * (guard_speed[i] + dq[i])), tau_max[i])
        tau = min(max(tau, lo), hi)
        tau_out[i] = tau
        r = abs(tau) * inv_tau_max[i]
        if r > ratio:
            ratio = r
    return ratio


tracking_tick = (
    numba.njit(cache=True, fastmath=False)(_tracking_tick_py) if AVAILABLE else _tracking_tick_py
)


def _reference_acceleration_py(
    s: float,  # segment phase in [0, 1]
    h: float,  # segment length [s], > 0
    c2: np.ndarray,  # (n,) segment coefficients [rad]
    c3: np.ndarray,
    out: np.ndarray,  # (n,) output: the reference's acceleration [rad/s²]
) -> None:
    """``out = (2 c2 + 6 s c3) / h²``, the arithmetic of
    :func:`robostar_sim.controller.segment_acceleration`, element by element."""
    six_s = 6.0 * s
    inv_h2 = 1.0 / (h * h)
    for i in range(out.shape[0]):
        out[i] = (2.0 * c2[i] + six_s * c3[i]) * inv_h2


reference_acceleration = (
    numba.njit(cache=True, fastmath=False)(_reference_acceleration_py)
    if AVAILABLE
    else _reference_acceleration_py
)


def warm_up(n: int) -> None:
    """Compile the tick (or load it from numba's disk cache: ~1 s cold, ~0.3 s cached) now, with
    the argument types of the control loop, instead of inside its first tracking period."""
    z, one = np.zeros(n), np.ones(n)
    reference_acceleration(0.0, 1.0, z, z, z.copy())
    tracking_tick(
        0.0,
        1.0,
        z,
        z,
        z,
        z,
        False,
        z,
        z.copy(),
        z,
        z,
        z,
        z,
        z,
        z,
        z,
        z,
        z,
        one,
        one,
        z,
        z,
        z,
        z.copy(),
    )

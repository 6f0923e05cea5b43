"""Turn a kinematic robot MJCF into the torque-controlled simulation model.

The project's robot (the G1 + Wuji hands MJCF of :mod:`robostar_core.robot`) is kinematic: joints,
limits, masses, and torque limits as joint `actuatorfrcrange`. :func:`build_sim_model` edits it with
`mujoco.MjSpec`:

* fixed pelvis (free joints removed) unless `fixed_base=False`;
* every existing actuator removed, then one `motor` actuator per hinge/slide joint, named after the
  joint, with `ctrlrange` = the joint's torque limit (so MuJoCo itself saturates too);
* armature raised to at least the per-group minimum of :mod:`robostar_sim.joints` (reflected rotor
  inertia; it is what keeps the light 20-DoF hands stable under a 500 Hz explicit PD loop);
* timestep and integrator from :class:`SimModelConfig`.

Joints are always addressed by name; :class:`SimModel` keeps the name -> qpos/dof/actuator maps.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from robostar_core.robot import EMBEDDED_SCENE, joint_limit
from robostar_sim.exceptions import ConfigError, MissingTorqueLimitError, UnknownJointError
from robostar_sim.joints import DEFAULT_GAINS, group_of

__all__ = [
    "GravityModel",
    "SimModel",
    "SimModelConfig",
    "build_sim_model",
    "default_model_path",
]


def default_model_path() -> Path:
    """The project's robot scene: the embedded G1 + Wuji hands of :mod:`robostar_core.robot`
    (`scene.xml`: the robot on its stand, floor, light and the `front` camera)."""
    return Path(EMBEDDED_SCENE)


@dataclass(frozen=True)
class SimModelConfig:
    """Options of :func:`build_sim_model`.

    Attributes:
        timestep: Physics step [s]. 2 ms = one physics step per 500 Hz control period. With the
            minimum armatures of :mod:`robostar_sim.joints` the stiffest finger loop (joint 2:
            kd 0.03, kp 0.6 on 0.0002 kg·m²) has kd·dt/I = 0.3 and kp·dt²/I = 0.012, inside the
            explicit stability region (kd·dt/I < 2); the test suite steps the scene under noisy
            control and fails on any MuJoCo warning.
        fixed_base: Remove free joints so the pelvis is welded to the world.
        integrator: MuJoCo integrator; implicitfast treats joint damping implicitly.
        jacobian: Constraint Jacobian layout; sparse is ~20 % faster than dense on the 57-DoF
            robot, whose arm-joint frictionloss adds one constraint row per joint.
        use_default_torque_limits: Fall back to the G1/Wuji defaults when a joint has no
            actuatorfrcrange (else raise :class:`MissingTorqueLimitError`).
        passive_unknown_joints: Leave joints whose name matches no G1/Wuji group unactuated
            (e.g. another hand in a user model) instead of raising :class:`UnknownJointError`.
    """

    timestep: float = 0.002
    fixed_base: bool = True
    integrator: mujoco.mjtIntegrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    jacobian: mujoco.mjtJacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    use_default_torque_limits: bool = True
    passive_unknown_joints: bool = False

    def __post_init__(self) -> None:
        if not (0 < self.timestep <= 0.01):
            raise ConfigError(f"timestep must be in (0, 0.01] s, got {self.timestep!r}")


@dataclass(frozen=True)
class SimModel:
    """A compiled torque-controlled model and its by-name joint maps.

    Attributes:
        model: The compiled MuJoCo model (one motor actuator per joint, same order as `names`).
        names: Actuated joint names, model order.
        qpos_adr: qpos address per joint, shape (n,).
        dof_adr: dof address per joint, shape (n,).
        lower: Lower position limits [rad], shape (n,) (-inf when the joint is unlimited).
        upper: Upper position limits [rad], shape (n,).
        torque_limit: Symmetric torque limits [N·m], shape (n,).
    """

    model: mujoco.MjModel
    names: tuple[str, ...]
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    torque_limit: np.ndarray

    def index(self, name: str) -> int:
        """Position of a joint in `names`."""
        try:
            return self.names.index(name)
        except ValueError:
            raise UnknownJointError(name, self.names) from None


def build_sim_model(
    source: str | Path | mujoco.MjSpec, *, config: SimModelConfig | None = None
) -> SimModel:
    """Build the torque-controlled simulation model from an MJCF file (or an `MjSpec`).

    Args:
        source: Path of the robot MJCF, or an `MjSpec` (edited in place).
        config: Timestep, base, integrator and torque-limit options.

    Raises:
        MissingTorqueLimitError: A joint has no actuatorfrcrange and defaults are disabled.
        UnknownJointError: A joint name matches no G1/Wuji group (its gains would be undefined)
            and `passive_unknown_joints` is off.
    """
    config = config or SimModelConfig()
    spec = source if isinstance(source, mujoco.MjSpec) else mujoco.MjSpec.from_file(str(source))
    spec.option.timestep = config.timestep
    spec.option.integrator = config.integrator
    spec.option.jacobian = config.jacobian
    if config.fixed_base:
        free = [j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
        for joint in free:
            spec.delete(joint)
        if free:  # keyframe qpos no longer fits the model
            for key in list(spec.keys):
                spec.delete(key)
    for actuator in list(spec.actuators):
        spec.delete(actuator)

    # Read ranges and force ranges from a compiled copy: autolimits / defaults are resolved there.
    probe = spec.compile()
    names: list[str] = []
    limits: list[float] = []
    for j in range(probe.njnt):
        if probe.jnt_type[j] not in (
            int(mujoco.mjtJoint.mjJNT_HINGE),
            int(mujoco.mjtJoint.mjJNT_SLIDE),
        ):
            continue
        name = mujoco.mj_id2name(probe, mujoco.mjtObj.mjOBJ_JOINT, j)
        try:
            group_of(name)  # raises UnknownJointError for a joint without gains
        except UnknownJointError:
            if config.passive_unknown_joints:
                continue
            raise
        if probe.jnt_actfrclimited[j]:
            lo, hi = probe.jnt_actfrcrange[j]
            limit = float(min(-lo, hi))
        elif config.use_default_torque_limits:
            limit = joint_limit(name).torque
        else:
            raise MissingTorqueLimitError(f"joint {name!r} has no actuatorfrcrange")
        if limit <= 0:
            raise MissingTorqueLimitError(f"joint {name!r} has a non-positive torque limit {limit}")
        names.append(name)
        limits.append(limit)

    for name, limit in zip(names, limits, strict=True):
        joint = spec.joint(name)
        joint.armature = max(joint.armature, DEFAULT_GAINS[group_of(name)].min_armature)
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.actfrcrange = [-limit, limit]
        spec.add_actuator(
            name=name,
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            ctrlrange=[-limit, limit],
        )
    model = spec.compile()

    jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    limited = model.jnt_limited[jid].astype(bool)
    lower = np.where(limited, model.jnt_range[jid, 0], -np.inf)
    upper = np.where(limited, model.jnt_range[jid, 1], np.inf)
    return SimModel(
        model=model,
        names=tuple(names),
        qpos_adr=model.jnt_qposadr[jid].copy(),
        dof_adr=model.jnt_dofadr[jid].copy(),
        lower=lower,
        upper=upper,
        torque_limit=np.asarray(limits, dtype=np.float64),
    )


class GravityModel:
    """Gravity torques of the model at a given pose (for feed-forward on hardware).

    `torque(q)` returns the joint torques [N·m] that hold the pose `q` (n,) [rad] still against
    gravity: MuJoCo's inverse dynamics (`mj_rne`) at zero velocity and acceleration.

    Args:
        sim_model: The model; `names` gives the joint order of `q` and of the result.
        names: Joints of `q` (default: all of `sim_model.names`).
    """

    def __init__(self, sim_model: SimModel, names: tuple[str, ...] | list[str] | None = None):
        self.sim_model = sim_model
        self.names = tuple(names) if names is not None else sim_model.names
        idx = np.array([sim_model.index(n) for n in self.names], dtype=np.int64)
        self._qadr = sim_model.qpos_adr[idx]
        self._dadr = sim_model.dof_adr[idx]
        self._data = mujoco.MjData(sim_model.model)
        self._out = np.zeros(sim_model.model.nv)

    def torque(self, q: np.ndarray) -> np.ndarray:
        """Gravity-holding torques [N·m], shape (len(names),), for positions q [rad]."""
        m, d = self.sim_model.model, self._data
        d.qpos[self._qadr] = q
        d.qvel[:] = 0.0
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_rne(m, d, 0, self._out)
        return self._out[self._dadr].copy()

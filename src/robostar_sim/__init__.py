"""robostar_sim: MuJoCo torque-PD tracking of the G1 and the real-hardware bridge (no torch).

Modules (one concept each):

* :mod:`~robostar_sim.joints` — joint groups by name, per-group gains / limits and their sources.
* :mod:`~robostar_sim.controller` — :class:`JointReferenceFollower` (interpolation, clamping,
  ramp-in, staleness) and :class:`TorquePD`; shared by the simulator and the bridge.
* :mod:`~robostar_sim.model` — kinematic robot MJCF -> torque-controlled :class:`SimModel`
  (motors named after joints, torque limits, armature, fixed pelvis); :class:`GravityModel`.
* :mod:`~robostar_sim.sim` — :class:`G1Sim` (500 Hz torque PD in MuJoCo, `track` for offline runs).
* :mod:`~robostar_sim.metrics` — Table 6 execution metrics.
* :mod:`~robostar_sim.render` — offscreen MP4 / GIF.
* :mod:`~robostar_sim.unitree_hg`, :mod:`~robostar_sim.g1_motors`, :mod:`~robostar_sim.dds` —
  the G1 low-level protocol (IDL types, CRC, motor slots, Cyclone DDS plumbing).
* :mod:`~robostar_sim.bridge`, :mod:`~robostar_sim.bridge_loop` — :class:`G1Bridge` for the real
  robot; :mod:`~robostar_sim.fake_robot` — :class:`FakeG1`, the loopback stand-in.
* :mod:`~robostar_sim.node`, :mod:`~robostar_sim.bridge_node` — the ROS 2 shells.
"""

from robostar_sim.controller import (
    FollowerCommand,
    FollowerConfig,
    FollowerState,
    JointReferenceFollower,
    TorquePD,
)
from robostar_sim.exceptions import (
    BridgeError,
    ConfigError,
    InvalidReferenceError,
    MissingTorqueLimitError,
    RobostarSimError,
    ShapeMismatchError,
    UnknownFrameError,
    UnknownJointError,
)
from robostar_sim.metrics import ExecutionMetrics, aggregate, execution_metrics
from robostar_sim.model import (
    GravityModel,
    SimModel,
    SimModelConfig,
    build_sim_model,
    default_model_path,
)
from robostar_sim.robot_interface import JointStateSample, RobotInterface
from robostar_sim.sim import G1Sim, SimConfig, TrackingResult

__all__ = [
    "BridgeError",
    "ConfigError",
    "ExecutionMetrics",
    "FollowerCommand",
    "FollowerConfig",
    "FollowerState",
    "G1Sim",
    "GravityModel",
    "InvalidReferenceError",
    "JointReferenceFollower",
    "JointStateSample",
    "MissingTorqueLimitError",
    "RobostarSimError",
    "RobotInterface",
    "ShapeMismatchError",
    "SimConfig",
    "SimModel",
    "SimModelConfig",
    "TorquePD",
    "TrackingResult",
    "UnknownFrameError",
    "UnknownJointError",
    "aggregate",
    "build_sim_model",
    "default_model_path",
    "execution_metrics",
]

"""The robot model and its spec: joint groups, limits, human correspondences, segment lengths.

``load_robot()`` returns the embedded G1 (rev 1.0 upper body on a stand) with two
Wuji-style 20-DoF hands (``robostar_core.robot.EMBEDDED_MJCF``), or a user's MJCF (e.g. a local
MuJoCo Menagerie ``unitree_g1`` with the vendor hands attached) given by path, relative paths
being looked up under ``$MENAGERIE_ROOT`` too. Joints are always mapped **by name**; the
spec stores each joint's qpos/dof address in the loaded model, so code never relies on the
model's joint order.

Frames: MuJoCo world, +x forward, +y left, +z up [m]. Angles [rad].
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final, Literal

import mujoco
import numpy as np

from robostar_core.robot import EMBEDDED_MJCF, joint_limit
from robostar_retarget.errors import RobotModelError

Side = Literal["left", "right"]
SIDES: Final[tuple[Side, Side]] = ("left", "right")
GROUPS: Final = ("waist", "left_arm", "right_arm", "left_hand", "right_hand")
WAIST_JOINTS: Final = ("waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint")
ARM_JOINT_KEYS: Final = (
    "shoulder_pitch",
    "shoulder_roll",
    "shoulder_yaw",
    "elbow",
    "wrist_roll",
    "wrist_pitch",
    "wrist_yaw",
)
N_FINGERS: Final = 5  # finger1 = thumb, 2 index, 3 middle, 4 ring, 5 pinky
N_FINGER_JOINTS: Final = 4

# Hand mount (third-party estimate; Wuji ships no mount transform): palm origin and orientation
# in the ``*_wrist_yaw_link`` frame; also the orientation of the ``*_wrist`` site.
MOUNT_POS: Final = np.array([0.0911, 0.0, 0.0])
MOUNT_QUAT: Final = np.array([0.7071068, 0.0, 0.7071068, 0.0])  # wxyz, palm +z = wrist +x
# Fingertip (URDF tip-link origin) in the right hand's link4 frame; left mirrors y.
WUJI_TIP_OFFSETS: Final = {
    1: (-0.00105, -0.0002, 0.0313),
    2: (-0.00105, 0.0002, 0.0267),
    3: (-0.00104909, 0.00020104, 0.0267),
    4: (-0.00105961, 0.000190451, 0.0267),
    5: (-0.00104464, 0.00021131, 0.0267),
}


def arm_joint_names(side: Side) -> tuple[str, ...]:
    """The 7 arm joint names of ``side`` in G1 SDK order (shoulder pitch ... wrist yaw)."""
    _check_side(side)
    return tuple(f"{side}_{k}_joint" for k in ARM_JOINT_KEYS)


def hand_joint_names(side: Side) -> tuple[str, ...]:
    """The 20 hand joint names ``{side}_finger{1..5}_joint{1..4}`` (finger-major order)."""
    _check_side(side)
    return tuple(
        f"{side}_finger{f}_joint{k}"
        for f in range(1, N_FINGERS + 1)
        for k in range(1, N_FINGER_JOINTS + 1)
    )


def _check_side(side: str) -> None:
    if side not in SIDES:
        raise RobotModelError(f"side must be 'left' or 'right', got {side!r}")


@dataclass(frozen=True)
class RobotSpec:
    """Everything the retargeter needs to know about a robot, keyed by joint/site name.

    Attributes:
        groups: group name -> joint names; groups are ``waist``, ``left_arm``, ``right_arm``,
            ``left_hand``, ``right_hand`` (a hand group is empty if the model has no
            Wuji-style hand on that side).
        joint_names: (n,) all controlled joints, concatenated in ``GROUPS`` order.
        qpos_adr: (n,) qpos address of each joint in the model it was built from.
        dof_adr: (n,) dof address of each joint.
        lower, upper: (n,) joint position limits [rad].
        velocity_limits: (n,) the speed references are planned within [rad/s]: the vendor
            maximum for the G1 joints, the table's ``command_velocity`` for the hands'.
        torque_limits: (n,) [N m].
        sites: correspondence name -> model site name. Keys: ``torso``, ``head`` and per side
            ``{side}_shoulder``, ``{side}_elbow``, ``{side}_wrist`` (oriented like the palm),
            ``{side}_palm``, ``{side}_finger{1..5}_tip`` (present only with a hand).
        segment_lengths: [m] at q = 0: ``{side}_upper_arm`` (shoulder-elbow),
            ``{side}_forearm`` (elbow-wrist), ``shoulder_width``, ``{side}_hand``
            (palm origin to middle fingertip; only with a hand).
        nq: size of the model's qpos.
        source: the MJCF path the model was loaded from ("" = the embedded model).
        fix_base: whether free joints were removed on loading.
    """

    groups: dict[str, tuple[str, ...]]
    joint_names: tuple[str, ...]
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity_limits: np.ndarray
    torque_limits: np.ndarray
    sites: dict[str, str]
    segment_lengths: dict[str, float]
    nq: int
    source: str = ""
    fix_base: bool = True
    _index: dict[str, int] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._index.update({n: i for i, n in enumerate(self.joint_names)})

    @property
    def n(self) -> int:
        """Number of controlled joints."""
        return len(self.joint_names)

    def index(self, joint_name: str) -> int:
        """Position of ``joint_name`` in ``joint_names``; raises :class:`RobotModelError`."""
        try:
            return self._index[joint_name]
        except KeyError:
            raise RobotModelError(
                f"unknown joint {joint_name!r}; known: {', '.join(self.joint_names)}"
            ) from None

    def group_indices(self, group: str) -> np.ndarray:
        """(k,) indices into ``joint_names`` of the joints of ``group``."""
        if group not in self.groups:
            raise RobotModelError(f"unknown group {group!r}; known: {', '.join(self.groups)}")
        return np.array([self._index[n] for n in self.groups[group]], dtype=int)

    def has_hand(self, side: Side) -> bool:
        """True when ``side`` carries a 20-DoF Wuji-style hand."""
        _check_side(side)
        return len(self.groups[f"{side}_hand"]) == N_FINGERS * N_FINGER_JOINTS

    def clamp(self, q: np.ndarray) -> np.ndarray:
        """Clip (..., n) joint positions to ``[lower, upper]`` [rad]."""
        return np.clip(q, self.lower, self.upper)

    def to_qpos(self, q: np.ndarray, qpos: np.ndarray) -> np.ndarray:
        """Write (n,) joint positions into a copy of a full (nq,) model qpos, by address."""
        out = np.array(qpos, dtype=float, copy=True)
        out[self.qpos_adr] = q
        return out

    def from_qpos(self, qpos: np.ndarray) -> np.ndarray:
        """Read the (n,) controlled joint positions from a full (..., nq) qpos."""
        return np.asarray(qpos)[..., self.qpos_adr]


def resolve_path(path: str | os.PathLike[str]) -> Path:
    """Return an existing MJCF path: as given, else relative to ``$MENAGERIE_ROOT``.

    Raises:
        RobotModelError: no such file (the message names every place looked at).
    """
    p = Path(path).expanduser()
    tried = [p]
    if p.is_file():
        return p
    root = os.environ.get("MENAGERIE_ROOT")
    if root and not p.is_absolute():
        q = Path(root).expanduser() / p
        tried.append(q)
        if q.is_file():
            return q
    raise RobotModelError(
        f"robot MJCF not found: {', '.join(str(t) for t in tried)}"
        + ("" if root else " (MENAGERIE_ROOT is not set)")
    )


def load_robot(
    path: str | os.PathLike[str] | None = None, *, fix_base: bool = True
) -> tuple[mujoco.MjModel, RobotSpec]:
    """Load the embedded robot (``path=None``) or a user MJCF and build its :class:`RobotSpec`.

    For a user model: with ``fix_base`` every free joint is removed (the pelvis becomes fixed,
    upper body on a stand) together with the keyframes (whose qpos no longer fits); missing
    correspondence sites are added at the conventional bodies (``*_shoulder_roll_link``,
    ``*_elbow_link``, ``*_wrist_yaw_link`` with the palm orientation, ``*_palm_link``,
    fingertip offsets on ``*_finger{f}_link4``). Joints other than the waist, arms and hands
    (legs, other hands' joints) stay in the model and are not controlled.

    Raises:
        RobotModelError: file not found, MJCF does not compile, or a required waist/arm joint
            or body is missing (the message names it).
    """
    source = "" if path is None else str(resolve_path(path))
    model = compile_mjspec(load_mjspec(source, fix_base=fix_base), source)
    spec = build_spec(model)
    return model, dataclasses.replace(spec, source=source, fix_base=fix_base)


def load_mjspec(source: str = "", *, fix_base: bool = True) -> mujoco.MjSpec:
    """The editable ``mujoco.MjSpec`` behind :func:`load_robot` ("" = embedded model)."""
    src = source or str(EMBEDDED_MJCF)
    try:
        spec = mujoco.MjSpec.from_file(src)
    except Exception as exc:  # mujoco raises ValueError with the parser message
        raise RobotModelError(f"cannot parse robot MJCF {src}: {exc}") from None
    if source:
        _adapt_user_spec(spec, fix_base=fix_base)
    return spec


def compile_mjspec(spec: mujoco.MjSpec, source: str = "") -> mujoco.MjModel:
    """Compile ``spec``; raises :class:`RobotModelError` with MuJoCo's message."""
    try:
        return spec.compile()
    except Exception as exc:
        raise RobotModelError(
            f"cannot compile robot MJCF {source or EMBEDDED_MJCF}: {exc}"
        ) from None


def _adapt_user_spec(spec: mujoco.MjSpec, *, fix_base: bool) -> None:
    if fix_base:
        for j in list(spec.joints):
            if j.type == mujoco.mjtJoint.mjJNT_FREE:
                spec.delete(j)
        for k in list(spec.keys):
            spec.delete(k)

    def add_site(name: str, body: str, pos=(0.0, 0.0, 0.0), quat=(1.0, 0.0, 0.0, 0.0)) -> None:
        if spec.site(name) is not None:
            return
        b = spec.body(body)
        if b is None:
            return  # required ones are checked in build_spec
        b.add_site(name=name, pos=list(pos), quat=list(quat), size=[0.006, 0, 0], group=5)

    add_site("torso", "torso_link")
    for side in SIDES:
        add_site(f"{side}_shoulder", f"{side}_shoulder_roll_link")
        add_site(f"{side}_elbow", f"{side}_elbow_link")
        add_site(f"{side}_wrist", f"{side}_wrist_yaw_link", quat=MOUNT_QUAT)
        if spec.body(f"{side}_palm_link") is not None:
            add_site(f"{side}_palm", f"{side}_palm_link")
        else:
            add_site(f"{side}_palm", f"{side}_wrist_yaw_link", pos=MOUNT_POS, quat=MOUNT_QUAT)
        for f in range(1, N_FINGERS + 1):
            tip = np.array(WUJI_TIP_OFFSETS[f])
            if side == "left":
                tip[1] = -tip[1]
            add_site(f"{side}_finger{f}_tip", f"{side}_finger{f}_link4", pos=tip)


def build_spec(model: mujoco.MjModel) -> RobotSpec:
    """Build the :class:`RobotSpec` of a compiled model, mapping joints and sites by name.

    Raises:
        RobotModelError: a waist/arm joint, or a shoulder/elbow/wrist site, is missing.
    """

    def joint_id(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def site_id(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)

    groups: dict[str, tuple[str, ...]] = {
        "waist": tuple(n for n in WAIST_JOINTS if joint_id(n) >= 0),
        "left_arm": arm_joint_names("left"),
        "right_arm": arm_joint_names("right"),
    }
    for side in SIDES:
        names = hand_joint_names(side)
        groups[f"{side}_hand"] = names if all(joint_id(n) >= 0 for n in names) else ()
    missing = [n for g in ("left_arm", "right_arm") for n in groups[g] if joint_id(n) < 0]
    if missing:
        raise RobotModelError(f"robot model lacks required arm joints: {', '.join(missing)}")
    joint_names = tuple(n for g in GROUPS for n in groups[g])

    ids = np.array([joint_id(n) for n in joint_names])
    bad = [n for n, i in zip(joint_names, ids, strict=True) if model.jnt_type[i] != 3]
    if bad:  # mjJNT_HINGE == 3
        raise RobotModelError(f"controlled joints must be hinges: {', '.join(bad)}")
    lower = model.jnt_range[ids, 0].astype(float).copy()
    upper = model.jnt_range[ids, 1].astype(float).copy()
    unlimited = ~model.jnt_limited[ids].astype(bool)
    lower[unlimited], upper[unlimited] = -np.pi, np.pi

    # velocity: the G1's vendor maximum (the arm QP's limit; the simulator and the bridge clamp
    # references to the lower command_velocity), the Wuji hands' command_velocity (headroom under
    # the vendor maximum for their position loop, see robostar_core.robot); torque: the model's
    # own range, else the shared table's fallback
    hand_joints = {n for g in ("left_hand", "right_hand") for n in groups[g]}
    vel = [
        joint_limit(n).command_velocity if n in hand_joints else joint_limit(n).velocity
        for n in joint_names
    ]
    tau = [
        float(model.jnt_actfrcrange[i, 1]) if model.jnt_actfrclimited[i] else joint_limit(n).torque
        for n, i in zip(joint_names, ids, strict=True)
    ]

    sites = {}
    for key in ("torso", "head"):
        if site_id(key) >= 0:
            sites[key] = key
    for side in SIDES:
        keys = [f"{side}_shoulder", f"{side}_elbow", f"{side}_wrist", f"{side}_palm"]
        if groups[f"{side}_hand"]:
            keys += [f"{side}_finger{f}_tip" for f in range(1, N_FINGERS + 1)]
        for key in keys:
            if site_id(key) < 0:
                raise RobotModelError(f"robot model lacks site {key!r}")
            sites[key] = key

    data = mujoco.MjData(model)
    qpos = model.qpos0.copy()
    qpos[model.jnt_qposadr[ids]] = np.clip(0.0, lower, upper)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)

    def xpos(key: str) -> np.ndarray:
        return data.site_xpos[site_id(sites[key])].copy()

    seg = {"shoulder_width": float(np.linalg.norm(xpos("left_shoulder") - xpos("right_shoulder")))}
    for side in SIDES:
        seg[f"{side}_upper_arm"] = float(
            np.linalg.norm(xpos(f"{side}_elbow") - xpos(f"{side}_shoulder"))
        )
        forearm = xpos(f"{side}_wrist") - xpos(f"{side}_elbow")
        seg[f"{side}_forearm"] = float(np.linalg.norm(forearm))
        if groups[f"{side}_hand"]:
            seg[f"{side}_hand"] = float(
                np.linalg.norm(xpos(f"{side}_finger3_tip") - xpos(f"{side}_palm"))
            )

    return RobotSpec(
        groups=groups,
        joint_names=joint_names,
        qpos_adr=model.jnt_qposadr[ids].astype(int).copy(),
        dof_adr=model.jnt_dofadr[ids].astype(int).copy(),
        lower=lower,
        upper=upper,
        velocity_limits=np.array(vel, dtype=float),
        torque_limits=np.array(tau, dtype=float),
        sites=sites,
        segment_lengths=seg,
        nq=int(model.nq),
    )

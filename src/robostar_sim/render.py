"""Offscreen rendering of a robot joint trajectory to MP4 / GIF, optionally beside the human.

MuJoCo renders from a fixed camera of the scene (the project scene has `front`); on a headless
machine set `MUJOCO_GL=osmesa` (or `egl`) BEFORE `mujoco` is first imported — the CLI
`scripts/render_run.py` does. The optional human panel draws the SMPL-X skeleton (positions from
:mod:`robostar_core.motion.fk`) with matplotlib, seen from the front (body +x to the right,
+y up).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import mujoco
import numpy as np

from robostar_sim.exceptions import ShapeMismatchError, UnknownFrameError
from robostar_sim.model import SimModel

__all__ = ["render_model", "render_trajectory", "robot_frames", "skeleton_panel"]


def render_model(source: str | Path | None = None, *, meshes: bool | None = None) -> SimModel:
    """The robot to draw: a scene (default: the project's) with the public G1's visual meshes.

    Args:
        source: Scene MJCF (default :func:`robostar_sim.model.default_model_path`).
        meshes: True = attach the public G1's meshes (:mod:`robostar_sim.g1_meshes`; raises
            ``ConfigError`` when they are not installed); False = primitives only; None = attach
            them when they are installed.

    Only visuals differ from :func:`robostar_sim.model.build_sim_model` of the same scene: masses,
    joints and collision geometry are the same.
    """
    from robostar_sim.g1_meshes import attach_g1_meshes, public_g1_dir
    from robostar_sim.model import build_sim_model, default_model_path

    spec = mujoco.MjSpec.from_file(str(source or default_model_path()))
    if meshes or (meshes is None and public_g1_dir() is not None):
        attach_g1_meshes(spec)
    return build_sim_model(spec)


def skeleton_panel(
    positions: np.ndarray,
    parents: Sequence[int],
    *,
    width: int,
    height: int,
    title: str = "human",
) -> np.ndarray:
    """RGB frames (T, height, width, 3) uint8 of a front view of a skeleton.

    Args:
        positions: Joint positions [m], shape (T, J, 3), SMPL-X body frame (+y up).
        parents: Parent index of each of the first len(parents) joints (-1 = root).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[2] != 3:
        raise ShapeMismatchError(f"positions must have shape (T, J, 3), got {pos.shape}")
    nb = min(len(parents), pos.shape[1])
    finite = pos[np.isfinite(pos).all(axis=2)]
    center = finite.mean(axis=0) if finite.size else np.zeros(3)
    span = float(np.ptp(finite[:, :2], axis=0).max()) if finite.size else 1.0
    half = 0.55 * max(span, 0.5)
    dpi = 100
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1))
    frames = np.empty((pos.shape[0], height, width, 3), dtype=np.uint8)
    for t in range(pos.shape[0]):
        ax.clear()
        ax.set_xlim(center[0] - half, center[0] + half)
        ax.set_ylim(center[1] - half * height / width, center[1] + half * height / width)
        ax.set_aspect("equal")
        ax.axis("off")
        for j in range(1, nb):
            p = parents[j]
            if p >= 0:
                seg = pos[t, [p, j]]
                ax.plot(seg[:, 0], seg[:, 1], color="tab:blue", linewidth=1.5)
        ax.text(0.03, 0.95, title, transform=ax.transAxes, fontsize=9, va="top")
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        frames[t] = rgba[:height, :width, :3]
    plt.close(fig)
    return frames


def _camera(model: mujoco.MjModel, camera: str) -> int | mujoco.MjvCamera:
    """A scene camera by name, or "" = a fixed front view of the upper body."""
    if camera:
        cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam < 0:
            raise UnknownFrameError(f"model has no camera {camera!r}")
        return cam
    free = mujoco.MjvCamera()
    free.type = mujoco.mjtCamera.mjCAMERA_FREE
    free.lookat[:] = (0.15, 0.0, 1.0)  # [m] world: in front of the chest of the robot
    free.distance, free.azimuth, free.elevation = 1.4, 180.0, -8.0  # [m], [deg], [deg]
    return free


def robot_frames(
    sim_model: SimModel,
    names: Sequence[str],
    positions: np.ndarray,
    *,
    camera: str = "",
    width: int = 640,
    height: int = 480,
) -> Iterator[np.ndarray]:
    """RGB frames (height, width, 3) uint8 of the robot at each row of ``positions`` [rad]
    (T, len(names)), posed kinematically (``mj_forward``) and seen from ``camera`` ("" = a
    fixed front view of the upper body: looking along -x at the point 1 m above the floor,
    0.15 m in front of the pelvis, from 1.4 m)."""
    model = sim_model.model
    q = np.asarray(positions, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != len(names) or q.shape[0] == 0:
        raise ShapeMismatchError(f"positions must have shape (T > 0, {len(names)}), got {q.shape}")
    cam = _camera(model, camera)
    qadr = sim_model.qpos_adr[[sim_model.index(n) for n in names]]
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height=height, width=width)
    try:
        for t in range(q.shape[0]):
            data.qpos[qadr] = q[t]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam)
            yield renderer.render()
    finally:
        renderer.close()


def render_trajectory(
    sim_model: SimModel,
    names: Sequence[str],
    positions: np.ndarray,
    fps: float,
    out_path: str | Path,
    *,
    camera: str = "",
    width: int = 640,
    height: int = 480,
    human: np.ndarray | None = None,
    progress: Callable[[int], object] | None = None,
) -> Path:
    """Render joint positions frame by frame (kinematically, :func:`robot_frames`) to a video.

    Args:
        sim_model: The robot model (a scene with a camera, e.g. the project `scene.xml`).
        names: Joint names of the columns.
        positions: Joint positions [rad], shape (T, len(names)).
        fps: Frame rate of `positions` and of the video [Hz].
        out_path: `.mp4` (H.264 through imageio-ffmpeg) or `.gif`.
        camera: Camera name in the scene; "" = a fixed front view of the upper body.
        width, height: Size of the robot panel [px].
        human: Optional RGB frames (T, H, W, 3) drawn left of the robot (see
            :func:`skeleton_panel`); H must equal `height`.
        progress: Called with 1 after each written frame (e.g. a tqdm bar's `update`).

    Returns:
        The written path.
    """
    import imageio.v2 as imageio

    q = np.asarray(positions, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != len(names) or q.shape[0] == 0:
        raise ShapeMismatchError(f"positions must have shape (T > 0, {len(names)}), got {q.shape}")
    if human is not None and (human.shape[0] != q.shape[0] or human.shape[1] != height):
        raise ShapeMismatchError(
            f"human panel {human.shape} must have {q.shape[0]} frames of height {height}"
        )
    _camera(sim_model.model, camera)  # a bad name fails before the file is created
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    kwargs = {"fps": fps} if out.suffix == ".mp4" else {"duration": 1.0 / fps, "loop": 0}
    frames = robot_frames(sim_model, names, q, camera=camera, width=width, height=height)
    with imageio.get_writer(out, **kwargs) as writer:
        for t, frame in enumerate(frames):
            if human is not None:
                frame = np.concatenate([human[t], frame], axis=1)
            writer.append_data(frame)
            if progress is not None:
                progress(1)
    return out

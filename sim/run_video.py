"""`video.mp4` of a run, replayed from its log after the run (the control loop never renders):
the logged joint positions and obstacle centres are put into a fresh copy of the scene and drawn
by MuJoCo's offscreen renderer (headless: MUJOCO_GL=egl or osmesa, DESIGN.md section 6), then
encoded by imageio-ffmpeg. Without a GL context the reason is returned instead."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from controller.interface import ObstacleState
from controller.robot_config import RobotConfig

FPS = 20
SIZE = (400, 304)  # width, height (multiples of 8 for the encoder)


def headless_gl() -> None:
    """Pick an offscreen GL backend before mujoco is imported, unless one is chosen already or a
    display exists."""
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"


def write_video(
    out: Path, cfg: RobotConfig, log: dict[str, np.ndarray], radii: list[float]
) -> str | None:
    """Render the run into `out` (mp4); returns None, or one line saying why there is no video."""
    import mujoco

    from sim.mujoco_robot import MujocoPanda
    from sim.panda_scene import build_scene

    robot = MujocoPanda(build_scene(cfg, radii))
    try:
        renderer = mujoco.Renderer(robot.model, SIZE[1], SIZE[0])
    except Exception as exc:  # no GL context on this machine
        return f"no video: MuJoCo cannot render here ({type(exc).__name__}: {exc})"
    try:
        import imageio_ffmpeg
    except ImportError as exc:
        return f"no video: {exc}"
    camera = mujoco.MjvCamera()
    camera.lookat[:] = (0.35, 0.0, 0.25)
    camera.distance, camera.azimuth, camera.elevation = 1.7, 150.0, -25.0
    t = log["time"]
    frames = np.searchsorted(t, np.arange(0.0, t[-1] + 1e-9, 1.0 / FPS))
    z = np.zeros((len(radii), 3))
    tmp = out.with_name(f".{out.name}.tmp.mp4")
    writer = imageio_ffmpeg.write_frames(str(tmp), SIZE, fps=FPS, quality=6, macro_block_size=8)
    writer.send(None)
    try:
        for k in frames:
            robot.set_joint_state(log["q"][k])
            obs = log["obstacle_position"][k]
            robot.set_obstacles(ObstacleState(obs, z, z.copy(), np.asarray(radii, dtype=float)))
            renderer.update_scene(robot.data, camera)
            writer.send(np.ascontiguousarray(renderer.render()))
        writer.close()
        os.replace(tmp, out)
    finally:
        renderer.close()
        tmp.unlink(missing_ok=True)
    return None

"""`video.mp4` of a run, replayed from its log after the run (the control loop never renders):
the logged joint positions and obstacle centres are put into a fresh copy of the scene and drawn
by MuJoCo's offscreen renderer (headless: MUJOCO_GL=egl or osmesa, docs/design.md section 6), then
encoded by imageio-ffmpeg. The rendering runs in a child process (`python -m sim.run_video LOG
OUT [--robot FILE]`): a GL context that cannot be made aborts the process that asks for it, so
only the child can die of it, and the run says in one line why there is no video."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from controller.robot_config import RobotConfig
from geometry.spheres import Spheres

FPS = 20
SIZE = (400, 304)  # width, height (multiples of 8 for the encoder)


def video_of_run(log_file: Path, out: Path, robot: Path | None = None) -> str | None:
    """Render the run whose log is `log_file` into `out` in a child process; None, or one line
    saying why there is no video."""
    env = dict(os.environ)
    if "MUJOCO_GL" not in env and not env.get("DISPLAY"):
        env["MUJOCO_GL"] = "egl"
    cmd = [sys.executable, "-m", "sim.run_video", str(log_file), str(out)]
    if robot is not None:
        cmd += ["--robot", str(robot)]
    try:
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    except subprocess.TimeoutExpired:
        return "no video: rendering took over 10 minutes"
    lines = [ln for ln in (done.stdout + done.stderr).splitlines() if ln.strip()]
    if done.returncode == 0 and out.exists():
        return lines[-1] if lines and lines[-1].startswith("no video") else None
    why = next((ln for ln in reversed(lines) if ln.startswith("no video")), None)
    return why or f"no video: the renderer process ended with code {done.returncode}"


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
            robot.set_obstacles(Spheres(obs, z, z.copy(), np.asarray(radii, dtype=float)))
            renderer.update_scene(robot.data, camera)
            writer.send(np.ascontiguousarray(renderer.render()))
        writer.close()
        os.replace(tmp, out)
    finally:
        renderer.close()
        tmp.unlink(missing_ok=True)
    return None


def main() -> None:
    ap = argparse.ArgumentParser(prog="python -m sim.run_video")
    ap.add_argument("log", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--robot", type=Path, default=None)
    args = ap.parse_args()
    from controller.robot_config import load_robot_config

    with np.load(args.log) as f:
        log = {k: f[k] for k in ("time", "q", "obstacle_position")}
        radii = [float(r) for r in f["obstacle_radius"]] if "obstacle_radius" in f.files else []
    why_not = write_video(args.out, load_robot_config(args.robot), log, radii)
    if why_not:
        print(why_not)


if __name__ == "__main__":
    main()

"""Developer tool: render close-up frames of an oracle episode at given times (two azimuths).

    MUJOCO_GL=egl .venv/bin/python tools/oracle_strip.py TASK HAND SEED t1,t2,... [OUT.png]
"""

import sys

import cv2
import mujoco
import numpy as np

import benchmark.env as E
from collectors.oracle import run_oracle


def main(argv: list[str]) -> None:
    task, hand, seed = argv[1], argv[2], int(argv[3])
    times = [float(x) for x in argv[4].split(",")]
    out = argv[5] if len(argv) > 5 else "/tmp/viz.png"
    env = E.make(task, hand=hand, render=False)
    w = env.world
    renderer = mujoco.Renderer(w.model, 240, 320)
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.elevation = 0.35, -20
    frames = []

    def record(obs, action, info):
        t = round(w.time, 1)
        if not any(abs(t - x) < 0.05 for x in times):
            return
        for azimuth in (90, 180):
            cam.lookat[:] = w.data.site_xpos[w.arm.site_id]
            cam.azimuth = azimuth
            renderer.update_scene(w.data, cam)
            img = renderer.render().copy()
            label = f"t={t} {info['status']} f={np.round(obs['fingertip_force'][:, 0], 1)}"
            cv2.putText(img, label, (2, 12), 0, 0.35, (255, 255, 255), 1)
            frames.append(img)

    res = run_oracle(env, seed, recorder=record)
    print(res.status, res.duration_s)
    if not frames:
        raise SystemExit(f"no frame at the times {times}: the episode lasted {res.duration_s:.1f} s")
    rows = [np.concatenate(frames[i : i + 2], 1) for i in range(0, len(frames), 2)]
    cv2.imwrite(out, np.concatenate(rows, 0)[:, :, ::-1])


if __name__ == "__main__":
    main(sys.argv)

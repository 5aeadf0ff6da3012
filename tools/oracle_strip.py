"""Developer tool: render close-up frames of an oracle episode at given times (two azimuths).

    MUJOCO_GL=egl .venv/bin/python tools/oracle_strip.py TASK HAND SEED t1,t2,... [OUT.png]
"""
import sys, numpy as np, mujoco, cv2
import benchmark.env as E
from collectors.oracle import run_oracle
task, hand, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
times = [float(x) for x in sys.argv[4].split(',')]
env = E.make(task, hand=hand, render=False)
w = env.world
r = mujoco.Renderer(w.model, 240, 320)
r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
cam = mujoco.MjvCamera(); cam.type = mujoco.mjtCamera.mjCAMERA_FREE
frames = []
info_lines = []
def rec(obs, a, info):
    t = round(w.time, 1)
    if any(abs(t - x) < 0.05 for x in times):
        for az in (90, 180):
            cam.lookat[:] = w.data.site_xpos[w.arm.site_id]; cam.distance = 0.35; cam.azimuth = az; cam.elevation = -20
            r.update_scene(w.data, cam); img = r.render().copy()
            cv2.putText(img, f"t={t} {info['status']} f={np.round(obs['fingertip_force'][:,0],1)}", (2, 12), 0, 0.35, (255,255,255), 1)
            frames.append(img)
res = run_oracle(env, seed, recorder=rec)
print(res.status, res.duration_s)
rows = [np.concatenate(frames[i:i+2], 1) for i in range(0, len(frames), 2)]
cv2.imwrite(sys.argv[5] if len(sys.argv) > 5 else '/tmp/viz.png', np.concatenate(rows, 0)[:, :, ::-1])

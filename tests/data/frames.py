# Makes tests/data/frames/: gymnasium's own rgb_array frames of Pendulum and
# MountainCarContinuous at known states, area-downsampled (exact box filter) to the
# observation sizes the renderer test checks, as binary PPM files, and index.csv
# naming each file's environment, size and state. Run with gymnasium 1.4.0,
# pygame 2.6.1 and numpy installed: python frames.py (from tests/data/).
import csv, os
import numpy as np
import gymnasium as gym


def area_downsample(img, w, h):
    """Each output pixel is the mean of the source area it covers (fractional overlaps weighted)."""
    H, W, _ = img.shape

    def weights(n_in, n_out):
        m = np.zeros((n_out, n_in))
        for o in range(n_out):
            lo, hi = o * n_in / n_out, (o + 1) * n_in / n_out
            for i in range(int(np.floor(lo)), int(np.ceil(hi))):
                m[o, i] = min(hi, i + 1) - max(lo, i)
        return m / m.sum(axis=1, keepdims=True)

    wy, wx = weights(H, h), weights(W, w)
    out = np.einsum("oy,yxc,px->opc", wy, img.astype(np.float64), wx)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


def write_ppm(path, img):
    h, w, _ = img.shape
    with open(path, "wb") as f:
        f.write(b"P6\n%d %d\n255\n" % (w, h))
        f.write(img.tobytes())


PENDULUM = [  # theta (0 = upright), last_u (None: no torque arrow, as after reset)
    (0.0, None), (np.pi, None), (0.5, 1.0), (-0.5, -1.0), (1.3, 2.0), (-2.0, -2.0),
    (2.7, 0.4), (-1.1, 1.6), (3.0, -0.7), (0.9, -1.9), (-2.9, 0.0), (1.9, None),
]
MOUNTAIN_CAR = [-1.2, -0.9, -0.5236, -0.3, 0.0, 0.2, 0.45, 0.6]
SIZES = [(64, 64), (84, 84)]

os.makedirs("frames", exist_ok=True)
rows = []
for env_id, states in [("Pendulum-v1", PENDULUM), ("MountainCarContinuous-v0", MOUNTAIN_CAR)]:
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    for k, state in enumerate(states):
        u = env.unwrapped
        if env_id.startswith("Pendulum"):
            theta, last_u = state
            u.state = np.array([theta, 0.0])
            u.last_u = None if last_u is None else np.float32(last_u)
            fields = (repr(float(theta)), "" if last_u is None else repr(float(last_u)))
        else:
            u.state = np.array([state, 0.0])
            fields = (repr(float(state)), "")
        full = env.render()
        for w, h in SIZES if k < 2 else SIZES[:1]:
            name = f"{env_id.split('-')[0].lower()}_{k:02d}_{w}x{h}.ppm"
            write_ppm(os.path.join("frames", name), area_downsample(full, w, h))
            rows.append((name, env_id, w, h) + fields)
    env.close()

with open(os.path.join("frames", "index.csv"), "w", newline="") as f:
    out = csv.writer(f, lineterminator="\n")
    out.writerow(["file", "env", "width", "height", "state", "last_u"])
    out.writerows(rows)

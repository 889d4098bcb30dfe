"""A PyTorch DrQ-style SAC-autotune learning Pendulum-v1 from pictures, timed.

The peer of rlsweep's pixel runs in `cargo xtask peers`, and what a new user
would write: gymnasium's own `rgb_array` frames (500 × 500) area-averaged to
`--size`, `--frames` stacked (padding at reset with the first frame, as
`FrameStackObservation(padding_type="reset")`), each action applied
`--action-repeat` times. The architecture is rlsweep's default pixel agent: an
encoder of 3 convolutions (32 filters, 3 × 3, strides 2, 2, 1, ReLU) then
linear → LayerNorm → tanh onto 50 features, trained by the critics' loss and
read detached by the actor; SAC with two critics and a learned α (initial
0.1, target entropy −|A|); target critics and a target encoder by Polyak
averaging (τ 0.01 and 0.05); DrQ's random shift (replicate-pad `--shift`,
random crop) on s and s' of every sampled transition; one update per agent
step after `--replay-min` transitions, the first episode random.

Prints one JSON line per test phase ({"episode", "test_mean"}) and a last one
with the environment steps per second of the whole run and the mean seconds
of an update.
"""

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn as nn  # noqa: E402
import torch.nn.functional as F  # noqa: E402

torch.set_num_threads(1)


def area_weights(n_in, n_out):
    """The (n_out × n_in) matrix of area averaging: each output cell the mean of the input span it covers."""
    w = np.zeros((n_out, n_in))
    scale = n_in / n_out
    for o in range(n_out):
        lo, hi = o * scale, (o + 1) * scale
        for i in range(int(np.floor(lo)), int(np.ceil(hi))):
            w[o, i] = max(0.0, min(hi, i + 1) - max(lo, i))
    return w / scale


class Pictures:
    """Pendulum-v1 seen through its stacked, downsampled frames, each action repeated."""

    def __init__(self, size, frames, repeat, seed):
        self.env = gym.make("Pendulum-v1", render_mode="rgb_array")
        self.size, self.frames, self.repeat, self.seed = size, frames, repeat, seed
        self.wh = None
        self.stack = []

    def picture(self):
        frame = self.env.render().astype(np.float64)
        if self.wh is None:
            self.wh = area_weights(frame.shape[0], self.size)
            self.ww = area_weights(frame.shape[1], self.size)
        rows = np.tensordot(self.wh, frame, axes=(1, 0))  # size × width × 3
        small = np.tensordot(rows, self.ww, axes=(1, 1)).transpose(0, 2, 1)  # size × size × 3
        return np.clip(np.rint(small), 0, 255).astype(np.uint8)

    def observation(self):
        return np.concatenate(self.stack, axis=2).transpose(2, 0, 1).copy()

    def reset(self):
        self.env.reset(seed=self.seed)
        self.seed += 1
        self.stack = [self.picture()] * self.frames
        return self.observation()

    def step(self, action):
        total, done = 0.0, False
        for _ in range(self.repeat):
            _, r, terminated, truncated, _ = self.env.step(action)
            total += r
            done = terminated or truncated
            if done:
                break
        self.stack = self.stack[1:] + [self.picture()]
        return self.observation(), total, done


class Encoder(nn.Module):
    def __init__(self, channels, size, features=50, filters=32):
        super().__init__()
        self.convs = nn.ModuleList(
            [nn.Conv2d(channels, filters, 3, 2), nn.Conv2d(filters, filters, 3, 2), nn.Conv2d(filters, filters, 3, 1)]
        )
        with torch.no_grad():
            flat = self.conv(torch.zeros(1, channels, size, size)).shape[1]
        self.fc, self.ln = nn.Linear(flat, features), nn.LayerNorm(features)

    def conv(self, x):
        for c in self.convs:
            x = F.relu(c(x))
        return x.flatten(1)

    def forward(self, obs):
        return torch.tanh(self.ln(self.fc(self.conv(obs / 255.0))))


def mlp(inputs, outputs):
    return nn.Sequential(nn.Linear(inputs, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(), nn.Linear(256, outputs))


class Actor(nn.Module):
    def __init__(self, features, actions, scale):
        super().__init__()
        self.net, self.scale = mlp(features, 2 * actions), scale

    def forward(self, x, deterministic=False):
        mean, log_std = self.net(x).chunk(2, dim=-1)
        log_std = log_std.clamp(-20, 2)
        if deterministic:
            return torch.tanh(mean) * self.scale, None
        u = mean + log_std.exp() * torch.randn_like(mean)
        a = torch.tanh(u)
        log_prob = (-0.5 * ((u - mean) / log_std.exp()) ** 2 - log_std - 0.5 * np.log(2 * np.pi)).sum(-1)
        log_prob -= torch.log(self.scale * (1 - a.pow(2)) + 1e-6).sum(-1)
        return a * self.scale, log_prob


def shift(obs, pad):
    """DrQ's random shift: replicate-pad each image by `pad`, crop it back at a random offset."""
    if pad == 0:
        return obs
    n, _, h, w = obs.shape
    padded = F.pad(obs, (pad, pad, pad, pad), mode="replicate")
    dy, dx = torch.randint(0, 2 * pad + 1, (2, n))
    return torch.stack([padded[i, :, dy[i] : dy[i] + h, dx[i] : dx[i] + w] for i in range(n)])


def polyak(target, online, tau):
    with torch.no_grad():
        for t, o in zip(target.parameters(), online.parameters()):
            t.lerp_(o, tau)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--size", type=int, default=64)
    p.add_argument("--frames", type=int, default=3)
    p.add_argument("--action-repeat", type=int, default=2)
    p.add_argument("--shift", type=int, default=4)
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--replay-min", type=int, default=500)
    p.add_argument("--test-every", type=int, default=5)
    p.add_argument("--tests", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    env = Pictures(a.size, a.frames, a.action_repeat, a.seed)
    test_env = Pictures(a.size, a.frames, a.action_repeat, 10_000 + a.seed)
    channels, scale = 3 * a.frames, float(env.env.action_space.high[0])

    encoder = Encoder(channels, a.size)
    encoder_target = Encoder(channels, a.size)
    encoder_target.load_state_dict(encoder.state_dict())
    actor = Actor(50, 1, scale)
    critics = nn.ModuleList([mlp(51, 1), mlp(51, 1)])
    critics_target = nn.ModuleList([mlp(51, 1), mlp(51, 1)])
    critics_target.load_state_dict(critics.state_dict())
    log_alpha = torch.tensor(np.log(0.1), requires_grad=True)
    critic_opt = torch.optim.Adam(list(critics.parameters()) + list(encoder.parameters()), lr=1e-3)
    actor_opt = torch.optim.Adam(actor.parameters(), lr=1e-3)
    alpha_opt = torch.optim.Adam([log_alpha], lr=1e-3)
    gamma, target_entropy = 0.99, -1.0

    capacity = 100_000
    obs_buf = np.zeros((capacity, channels, a.size, a.size), np.uint8)
    next_buf = np.zeros_like(obs_buf)
    act_buf = np.zeros((capacity, 1), np.float32)
    rew_buf = np.zeros((capacity, 1), np.float32)
    stored = 0

    def q(nets, x, act):
        return [c(torch.cat([x, act], -1)) for c in nets]

    def update():
        idx = rng.integers(0, min(stored, capacity), a.batch)
        s = shift(torch.from_numpy(obs_buf[idx]).float(), a.shift)
        s2 = shift(torch.from_numpy(next_buf[idx]).float(), a.shift)
        act, r = torch.from_numpy(act_buf[idx]), torch.from_numpy(rew_buf[idx])
        alpha = log_alpha.exp().detach()
        x = encoder(s)
        with torch.no_grad():
            a2, logp2 = actor(encoder(s2))
            q2 = torch.min(*q(critics_target, encoder_target(s2), a2))
            # Pendulum's episodes end only by the time limit: no terminal states.
            y = r + gamma * (q2 - alpha * logp2.unsqueeze(-1))
        q1, q2b = q(critics, x, act)
        critic_loss = F.mse_loss(q1, y) + F.mse_loss(q2b, y)
        critic_opt.zero_grad()
        critic_loss.backward()
        critic_opt.step()
        xd = x.detach()
        pa, logp = actor(xd)
        actor_loss = (alpha * logp - torch.min(*q(critics, xd, pa)).squeeze(-1)).mean()
        actor_opt.zero_grad()
        actor_loss.backward()
        actor_opt.step()
        alpha_loss = -(log_alpha * (logp.detach() + target_entropy)).mean()
        alpha_opt.zero_grad()
        alpha_loss.backward()
        alpha_opt.step()
        polyak(critics_target, critics, 0.01)
        polyak(encoder_target, encoder, 0.05)

    started, env_steps, update_s, updates = time.perf_counter(), 0, 0.0, 0
    for episode in range(1, a.episodes + 1):
        obs, done = env.reset(), False
        while not done:
            if episode == 1:
                action = rng.uniform(-scale, scale, 1).astype(np.float32)
            else:
                with torch.no_grad():
                    action = actor(encoder(torch.from_numpy(obs).float()[None]))[0][0].numpy()
            next_obs, reward, done = env.step(action)
            i = stored % capacity
            obs_buf[i], next_buf[i], act_buf[i], rew_buf[i] = obs, next_obs, action, reward
            stored += 1
            env_steps += a.action_repeat
            obs = next_obs
            if stored >= a.replay_min:
                t = time.perf_counter()
                update()
                update_s += time.perf_counter() - t
                updates += 1
        if episode % a.test_every == 0:
            returns = []
            for _ in range(a.tests):
                o, d, total = test_env.reset(), False, 0.0
                while not d:
                    with torch.no_grad():
                        act = actor(encoder(torch.from_numpy(o).float()[None]), deterministic=True)[0][0].numpy()
                    o, r, d = test_env.step(act)
                    total += r
                returns.append(total)
            print(json.dumps({"episode": episode, "test_mean": float(np.mean(returns))}), flush=True)
    whole = time.perf_counter() - started
    print(
        json.dumps(
            {
                "env_steps": env_steps,
                "env_steps_per_s": env_steps / whole,
                "update_s": update_s / max(updates, 1),
                "updates": updates,
                "seconds": whole,
            }
        ),
        flush=True,
    )


if __name__ == "__main__":
    main()

"""One training run of a Python peer (Stable-Baselines3 or SBX), timed.

Run by `cargo xtask peers` inside its own virtual environment, pinned to one
core. Trains `--algorithm` on Pendulum-v1 with the network, batch, update
schedule and step count rlsweep's side of the comparison uses, and prints one
JSON line: the environment steps per second of the whole `learn` call, and of
its second half (after any JIT compilation).
"""

import argparse
import json
import os
import time

# One thread, as rlsweep's runs: set before torch and jax load.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
os.environ.setdefault("JAX_PLATFORMS", "cpu")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.noise import NormalActionNoise  # noqa: E402


class StepClock(BaseCallback):
    """Records when each environment step ended."""

    def __init__(self):
        super().__init__()
        self.ends = []

    def _on_step(self) -> bool:
        self.ends.append(time.perf_counter())
        return True


def build(library, algorithm, env, batch, learning_starts, seed):
    if library == "sb3":
        import torch
        from stable_baselines3 import DDPG, SAC, TD3

        torch.set_num_threads(1)
    else:
        from sbx import DDPG, SAC, TD3
    kwargs = dict(
        learning_starts=learning_starts,
        batch_size=batch,
        train_freq=1,
        gradient_steps=1,
        buffer_size=1_000_000,
        policy_kwargs=dict(net_arch=[256, 256]),
        seed=seed,
        verbose=0,
    )
    if library == "sb3":
        kwargs["device"] = "cpu"
    if algorithm == "sac_autotune":
        return SAC("MlpPolicy", env, ent_coef="auto", **kwargs)
    if algorithm == "sac":
        return SAC("MlpPolicy", env, ent_coef=0.2, **kwargs)
    noise = NormalActionNoise(np.zeros(1), 0.1 * np.ones(1))
    if algorithm == "td3":
        return TD3("MlpPolicy", env, action_noise=noise, policy_delay=2, **kwargs)
    if algorithm == "ddpg":
        return DDPG("MlpPolicy", env, action_noise=noise, **kwargs)
    raise SystemExit(f"unknown algorithm {algorithm!r}: choose sac, sac_autotune, td3 or ddpg")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--library", choices=["sb3", "sbx"], required=True)
    p.add_argument("--algorithm", required=True)
    p.add_argument("--batch", type=int, required=True)
    p.add_argument("--steps", type=int, default=6000)
    p.add_argument("--learning-starts", type=int, default=256)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    env = gym.make("Pendulum-v1")
    model = build(a.library, a.algorithm, env, a.batch, a.learning_starts, a.seed)
    clock = StepClock()
    start = time.perf_counter()
    model.learn(total_timesteps=a.steps, callback=clock, progress_bar=False)
    end = time.perf_counter()
    half = len(clock.ends) // 2
    steady = (len(clock.ends) - half) / (clock.ends[-1] - clock.ends[half - 1])
    print(json.dumps({"steps": len(clock.ends), "seconds": end - start, "steps_per_s": a.steps / (end - start),
                      "steady_steps_per_s": steady}))


if __name__ == "__main__":
    main()

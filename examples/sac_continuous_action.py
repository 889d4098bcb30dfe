"""Soft Actor-Critic for continuous actions, written in the single-file style of
CleanRL's sac_continuous_action.py (Haarnoja et al. 2018, with the automatic
entropy tuning of the 2019 follow-up). It knows nothing of rlsweep: it logs
TensorBoard scalars under runs/, as CleanRL does, and rlsweep reads them.

    python sac_continuous_action.py --seed 1 --env-id Pendulum-v1 --learning-rate 1e-3
"""

import argparse
import random
import time

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
from torch.utils.tensorboard import SummaryWriter


def parse_args():
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--env-id", type=str, default="Pendulum-v1")
    p.add_argument("--total-timesteps", type=int, default=15000)
    p.add_argument("--learning-rate", type=float, default=1e-3, help="Adam rate of the actor, the critics and log α")
    p.add_argument("--buffer-size", type=int, default=1_000_000)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--tau", type=float, default=0.005)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--learning-starts", type=int, default=1000)
    p.add_argument("--policy-frequency", type=int, default=2)
    p.add_argument("--hidden", type=int, default=256)
    return p.parse_args()


class QNetwork(nn.Module):
    def __init__(self, obs_dim, act_dim, hidden):
        super().__init__()
        self.fc1 = nn.Linear(obs_dim + act_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc3 = nn.Linear(hidden, 1)

    def forward(self, x, a):
        x = F.relu(self.fc1(torch.cat([x, a], 1)))
        x = F.relu(self.fc2(x))
        return self.fc3(x)


LOG_STD_MAX = 2
LOG_STD_MIN = -5


class Actor(nn.Module):
    def __init__(self, obs_dim, act_dim, hidden, low, high):
        super().__init__()
        self.fc1 = nn.Linear(obs_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc_mean = nn.Linear(hidden, act_dim)
        self.fc_logstd = nn.Linear(hidden, act_dim)
        self.register_buffer("action_scale", torch.tensor((high - low) / 2.0, dtype=torch.float32))
        self.register_buffer("action_bias", torch.tensor((high + low) / 2.0, dtype=torch.float32))

    def forward(self, x):
        x = F.relu(self.fc1(x))
        x = F.relu(self.fc2(x))
        mean = self.fc_mean(x)
        log_std = torch.tanh(self.fc_logstd(x))
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (log_std + 1)
        return mean, log_std

    def get_action(self, x):
        mean, log_std = self(x)
        normal = torch.distributions.Normal(mean, log_std.exp())
        x_t = normal.rsample()
        y_t = torch.tanh(x_t)
        action = y_t * self.action_scale + self.action_bias
        log_prob = normal.log_prob(x_t) - torch.log(self.action_scale * (1 - y_t.pow(2)) + 1e-6)
        return action, log_prob.sum(1, keepdim=True), torch.tanh(mean) * self.action_scale + self.action_bias


class ReplayBuffer:
    def __init__(self, size, obs_dim, act_dim):
        self.obs = np.zeros((size, obs_dim), np.float32)
        self.next_obs = np.zeros((size, obs_dim), np.float32)
        self.actions = np.zeros((size, act_dim), np.float32)
        self.rewards = np.zeros((size, 1), np.float32)
        self.dones = np.zeros((size, 1), np.float32)
        self.size, self.n, self.at = size, 0, 0

    def add(self, obs, next_obs, action, reward, done):
        i = self.at
        self.obs[i], self.next_obs[i], self.actions[i], self.rewards[i], self.dones[i] = obs, next_obs, action, reward, done
        self.at = (i + 1) % self.size
        self.n = min(self.n + 1, self.size)

    def sample(self, batch, rng):
        i = rng.integers(0, self.n, batch)
        t = lambda a: torch.as_tensor(a[i])
        return t(self.obs), t(self.actions), t(self.next_obs), t(self.rewards), t(self.dones)


def main():
    args = parse_args()
    run_name = f"{args.env_id}__sac__{args.seed}__{int(time.time())}"
    writer = SummaryWriter(f"runs/{run_name}")
    writer.add_text("hyperparameters", "|param|value|\n|-|-|\n" + "\n".join(f"|{k}|{v}|" for k, v in vars(args).items()))

    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)

    env = gym.wrappers.RecordEpisodeStatistics(gym.make(args.env_id))
    env.action_space.seed(args.seed)
    obs_dim = env.observation_space.shape[0]
    act_dim = env.action_space.shape[0]
    low, high = env.action_space.low, env.action_space.high

    actor = Actor(obs_dim, act_dim, args.hidden, low, high)
    qf1, qf2 = QNetwork(obs_dim, act_dim, args.hidden), QNetwork(obs_dim, act_dim, args.hidden)
    qf1_target, qf2_target = QNetwork(obs_dim, act_dim, args.hidden), QNetwork(obs_dim, act_dim, args.hidden)
    qf1_target.load_state_dict(qf1.state_dict())
    qf2_target.load_state_dict(qf2.state_dict())
    q_optimizer = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), lr=args.learning_rate)
    actor_optimizer = torch.optim.Adam(actor.parameters(), lr=args.learning_rate)

    # Automatic entropy tuning: target_entropy = −|A|.
    target_entropy = -float(act_dim)
    log_alpha = torch.zeros(1, requires_grad=True)
    alpha = log_alpha.exp().item()
    a_optimizer = torch.optim.Adam([log_alpha], lr=args.learning_rate)

    rb = ReplayBuffer(min(args.buffer_size, args.total_timesteps), obs_dim, act_dim)
    start_time = time.time()
    obs, _ = env.reset(seed=args.seed)
    for global_step in range(args.total_timesteps):
        if global_step < args.learning_starts:
            action = env.action_space.sample()
        else:
            with torch.no_grad():
                action, _, _ = actor.get_action(torch.as_tensor(obs[None], dtype=torch.float32))
            action = action[0].numpy()
        next_obs, reward, terminated, truncated, info = env.step(action)
        rb.add(obs, next_obs, action, reward, float(terminated))
        obs = next_obs
        if terminated or truncated:
            writer.add_scalar("charts/episodic_return", info["episode"]["r"], global_step)
            writer.add_scalar("charts/episodic_length", info["episode"]["l"], global_step)
            obs, _ = env.reset()

        if global_step < args.learning_starts:
            continue
        b_obs, b_actions, b_next_obs, b_rewards, b_dones = rb.sample(args.batch_size, rng)
        with torch.no_grad():
            next_actions, next_log_pi, _ = actor.get_action(b_next_obs)
            min_q_next = torch.min(qf1_target(b_next_obs, next_actions), qf2_target(b_next_obs, next_actions))
            min_q_next = min_q_next - alpha * next_log_pi
            next_q_value = b_rewards + (1 - b_dones) * args.gamma * min_q_next
        qf1_loss = F.mse_loss(qf1(b_obs, b_actions), next_q_value)
        qf2_loss = F.mse_loss(qf2(b_obs, b_actions), next_q_value)
        q_optimizer.zero_grad()
        (qf1_loss + qf2_loss).backward()
        q_optimizer.step()

        if global_step % args.policy_frequency == 0:
            # TD3-style delayed update, compensated by as many actor steps.
            for _ in range(args.policy_frequency):
                pi, log_pi, _ = actor.get_action(b_obs)
                min_q_pi = torch.min(qf1(b_obs, pi), qf2(b_obs, pi))
                actor_loss = (alpha * log_pi - min_q_pi).mean()
                actor_optimizer.zero_grad()
                actor_loss.backward()
                actor_optimizer.step()

                with torch.no_grad():
                    _, log_pi, _ = actor.get_action(b_obs)
                alpha_loss = (-log_alpha.exp() * (log_pi + target_entropy)).mean()
                a_optimizer.zero_grad()
                alpha_loss.backward()
                a_optimizer.step()
                alpha = log_alpha.exp().item()

        # soft_update: θ' ← τθ + (1 − τ)θ'
        for net, target in ((qf1, qf1_target), (qf2, qf2_target)):
            for p, tp in zip(net.parameters(), target.parameters()):
                tp.data.copy_(args.tau * p.data + (1 - args.tau) * tp.data)

        if global_step % 100 == 0:
            writer.add_scalar("losses/qf_loss", (qf1_loss.item() + qf2_loss.item()) / 2, global_step)
            writer.add_scalar("losses/actor_loss", actor_loss.item(), global_step)
            writer.add_scalar("losses/alpha", alpha, global_step)
            writer.add_scalar("charts/SPS", int(global_step / (time.time() - start_time)), global_step)

    env.close()
    writer.close()


if __name__ == "__main__":
    main()

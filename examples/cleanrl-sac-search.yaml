# A search over a program of one's own: the CleanRL-style SAC of
# cleanrl-sac.yaml (sac_continuous_action.py, beside this file; torch +
# gymnasium + tensorboard) on Pendulum-v1, its learning rate and τ sampled
# log-uniformly. The scheduler's budget goes into the command through the
# `{total_timesteps}` placeholder: each rung restarts the program with the
# rung's budget (rlsweep cannot continue a program it does not own; a
# program that resumes from its own working folder could). The script logs no
# test phases, so the objective reads its training episodes' returns: the
# mean of the last 5 up to the budget.
#
#     rlsweep sweep examples/cleanrl-sac-search.yaml
#
# `python` must be on PATH with torch, gymnasium and tensorboard importable.
name: cleanrl-sac-search
description: CleanRL-style SAC (PyTorch) on Pendulum-v1, run as a program — a successive-halving search over the learning rate and τ
env: Pendulum-v1
program:
  command: [python, sac_continuous_action.py, --seed, "{seed}", --env-id, "{env}",
            --learning-rate, "{learning_rate}", --tau, "{tau}", --total-timesteps, "{total_timesteps}"]
  inputs: [sac_continuous_action.py]
  metrics:
    format: tensorboard
    path: "runs/**/events.out.tfevents.*"
    x: global_step
    episode_return: charts/episodic_return
  timeout: 1h
search:
  space:
    learning_rate: {log_uniform: [1e-4, 3e-3]}
    tau: {log_uniform: [0.001, 0.05]}
  sampler: sobol
  configurations: 8
  tuning_seeds: 2
  objective: {last_tests: 5}
  aggregate: mean
  scheduler: {min_timesteps: 2000, max_timesteps: 8000, eta: 2}
  final: {top: 1, seeds: 3}
report:
  final_return: {last_tests: 5}
  step_grid: 500

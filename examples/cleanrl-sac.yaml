# A training program of one's own as the runs of a sweep: a CleanRL-style SAC
# (sac_continuous_action.py, beside this file; torch + gymnasium + tensorboard)
# for 3 seeds × 2 learning rates on Pendulum-v1. rlsweep fills the command per
# run, copies the script into the run's working folder (its SHA-256 is part
# of every run id), and reads the TensorBoard scalars the script logs; the
# report aligns the runs on a common grid of environment steps.
#
#     rlsweep sweep examples/cleanrl-sac.yaml && rlsweep report reports/cleanrl-sac
#
# `python` must be on PATH with torch, gymnasium and tensorboard importable.
name: cleanrl-sac
description: CleanRL-style SAC (PyTorch) on Pendulum-v1, run as a program — 3 seeds × 2 learning rates
env: Pendulum-v1
seeds: 3
grid:
  learning_rate: [3.0e-4, 1.0e-3]
params:
  total_timesteps: 10000
program:
  command: [python, sac_continuous_action.py, --seed, "{seed}", --env-id, "{env}",
            --learning-rate, "{learning_rate}", --total-timesteps, "{total_timesteps}"]
  inputs: [sac_continuous_action.py]
  metrics:
    format: tensorboard
    path: "runs/**/events.out.tfevents.*"
    x: global_step
    episode_return: charts/episodic_return
  timeout: 1h
report:
  final_return: {last_tests: 10}
  step_grid: 500
  notes:
    - "A program logging no test phases: each run's final return is the mean of its training return at the last 10 points of the 500-step grid (environment steps 5,500 to 10,000 at most), each point the return of the last episode that ended at or before it."

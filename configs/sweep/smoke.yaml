# Two short runs (two seeds) of the residual config: what CI runs on a local Ray instance
# (tests/test_train_sweep.py) to check the sweep machinery end to end, not to learn anything.
algo: ppo
env: spaceplane_env/TVCAttitude-v0
config: configs/train/ppo_residual_rolltvc.yaml
total_timesteps: 2048
seeds: [0, 1]
grid: {}
# small rollouts, no validation during training: the sweep's evaluation scores the final models
overrides: {n_envs: 8, n_steps: 128, batch_size: 256, n_epochs: 2, eval_freq: 0}
evaluate: {suite: validation, mach: [10.0], seeds: [0]}

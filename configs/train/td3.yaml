# TD3 hyperparameters, keyed by env id (rl-baselines3-zoo style); see sac.yaml for the
# train.train keys. Floats as 1.0e-3 (PyYAML).
spaceplane_env/TVCAttitude-v0:
  n_timesteps: 300000
  policy: MlpPolicy
  n_envs: 1
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  env_kwargs: {mach: [5.0, 20.0]}
  train_faults: training
  eval_faults: validation
  # best_model.zip by success rate over the grid: every validation scenario x eval_grid_mach x
  # eval_grid_seeds; ties by fewer losses of control, then lower integrated angle error
  # (eval_selection: return keeps SB3's EvalCallback: best mean return over n_eval_episodes,
  # Mach drawn in eval_mach).
  eval_selection: success
  eval_grid_mach: [5.0, 10.0, 15.0, 20.0]
  eval_grid_seeds: [0]
  eval_mach: [5.0, 20.0]
  eval_freq: 10000
  n_eval_episodes: 16
  torch_threads: 1
  # Gaussian exploration noise on the normalised action (std per action entry).
  action_noise: {type: normal, sigma: 0.1}
  # SB3 TD3 arguments.
  learning_rate: 1.0e-3
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.98
  train_freq: 8
  gradient_steps: 8
  policy_delay: 2
  target_policy_noise: 0.1
  target_noise_clip: 0.3
  policy_kwargs: {net_arch: [256, 256]}

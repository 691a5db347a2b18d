# SAC hyperparameters, keyed by env id (rl-baselines3-zoo style). Keys that are not SB3
# constructor arguments are read by train.train (see train/config.py: META_KEYS).
# Floats are written with a dot and a signed exponent (1.0e-3) so PyYAML reads them as floats.
spaceplane_env/TVCAttitude-v0:
  n_timesteps: 300000
  policy: MlpPolicy
  n_envs: 1
  # Observation normalisation (running mean/std, saved as vecnormalize.pkl next to the model).
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  # Training env: 1 deg alpha step (the env's default task) at a Mach number drawn per episode,
  # one fault scenario per episode from configs/faults/training.yaml.
  env_kwargs: {mach: [5.0, 20.0]}
  train_faults: training
  # Eval callback (picks best_model.zip): every scenario of the validation suite in turn
  # (configs/faults/validation.yaml), never the held-out suite the results are scored on.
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
  # SB3 SAC arguments.
  learning_rate: 7.3e-4
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.02
  gamma: 0.98
  train_freq: 8
  gradient_steps: 8
  ent_coef: auto
  use_sde: false
  policy_kwargs: {net_arch: [256, 256]}

# TVCAttitude-v1, issue 20's fourth design with a cost on the agent's action: as
# ppo_v1_omegadot.yaml (the agent sets the gain 1 + 0.9 a at which indi-ft reads its measured
# angular acceleration, its last 4 observations, gSDE noise drawn once per rollout, the
# envelope-shaped reward), and the reward pays 0.02 mean(a^2) per step, so that the agent
# leaves the gain at 1 where a lower one buys nothing: without it the agent's gains overshoot
# stuck nozzles at the limits (ppo_v1_omegadot: 0.81 of the held-out stuck corners, indi-ft
# 1.00). Not told of any fault; checkpoints chosen on v1_validation. Floats as 1.0e-3.
spaceplane_env/TVCAttitude-v1:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 64
  vec_env: batched
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  env_kwargs:
    mach: [5.0, 20.0]
    action_mode: gimbal_cutoff
    allocation: roll-tvc
    config: {reward: {angle_scale_deg: 0.25, w_track: 0.3, w_effort: 0.01}}
  train_faults: v1_training
  eval_faults: v1_validation
  eval_selection: success
  eval_grid_mach: [5.0, 10.0, 15.0, 20.0]
  eval_grid_seeds: [0]
  eval_mach: [5.0, 20.0]
  eval_freq: 50000
  n_eval_episodes: 16
  torch_threads: 1
  residual: {base: indi-ft, target: omega_dot_gain, scale: 0.9, penalty: 0.02}
  shaping: {weight: 1.0, after_s: 4.0, band_fraction: 0.02, off_axis_deg: 0.4}
  frame_stack: 4
  learning_rate: 3.0e-4
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: -1
  policy_kwargs: {net_arch: {pi: [128, 128], vf: [128, 128]}, log_std_init: -3.0, activation_fn: tanh}

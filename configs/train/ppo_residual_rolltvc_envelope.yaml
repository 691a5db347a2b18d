# As ppo_residual_rolltvc.yaml, plus training-reward terms for the success envelope's thresholds
# (train.envs.EnvelopeShaping: from 4 s into the episode, 0.1 per step for the commanded axis
# outside 2 % of the step and 0.1 per other axis more than 0.4 deg off its command).
spaceplane_env/TVCAttitude-v0:
  n_timesteps: 2000000
  policy: MlpPolicy
  # Sub-envs stepped in one process (DummyVecEnv): one rollout = n_envs * n_steps steps.
  n_envs: 8
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  # Training reward: the tracking scale narrowed to 0.5 deg (the envelope's 2 % band and 0.5 deg
  # off-axis limit sit where the default 2 deg scale's tanh is flat) and the effort weight cut (it
  # penalises the base's own deflections, which a stuck engine makes large). Success is scored
  # by the envelope, not the reward.
  env_kwargs:
    mach: [5.0, 20.0]
    action_mode: gimbal
    allocation: roll-tvc
    config: {reward: {angle_scale_deg: 0.5, w_effort: 0.01}}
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
  eval_freq: 20000
  n_eval_episodes: 16
  torch_threads: 1
  # penalty: the training reward pays 0.05 mean(a_agent^2) per step for the residual itself, so
  # the agent leaves INDI's command only where tracking gains from it
  residual: {base: indi, scale: 0.25, penalty: 0.05}
  shaping: {weight: 0.1, after_s: 4.0, band_fraction: 0.02, off_axis_deg: 0.4}
  # SB3 PPO arguments.
  learning_rate: 1.0e-4
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 4
  policy_kwargs: {net_arch: {pi: [128, 128], vf: [128, 128]}, log_std_init: -2.0, activation_fn: tanh}

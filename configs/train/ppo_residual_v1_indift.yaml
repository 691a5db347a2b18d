# TVCAttitude-v1 (the vehicle's own sensors, engine cutoff; issue 20's starting point): PPO
# learning a residual on indi-ft (INDI, roll-capable assignment, onboard fault detection and
# cutoff) in action_mode gimbal_cutoff: action = clip(a_indi-ft + scale * a_agent) on the six
# gimbal angles, the roll torque and the three cutoff channels (indi-ft holds them at -1 until
# its detection cuts; with scale 0.25 a residual in [-1, 1] cannot lift a kept channel above 0,
# so cutting stays indi-ft's decision in this design). Not told of any fault. Training on
# v1's training suite (in-episode onsets, stuck angles anywhere, combined faults), checkpoints
# chosen on v1_validation. Floats as 1.0e-3.
spaceplane_env/TVCAttitude-v1:
  n_timesteps: 2000000
  policy: MlpPolicy
  n_envs: 64
  vec_env: batched
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  env_kwargs:
    mach: [5.0, 20.0]
    action_mode: gimbal_cutoff
    allocation: roll-tvc
    config: {reward: {angle_scale_deg: 0.5, w_effort: 0.01}}
  train_faults: v1_training
  eval_faults: v1_validation
  eval_selection: success
  eval_grid_mach: [5.0, 10.0, 15.0, 20.0]
  eval_grid_seeds: [0]
  eval_mach: [5.0, 20.0]
  eval_freq: 20000
  n_eval_episodes: 16
  torch_threads: 1
  residual: {base: indi-ft, scale: 0.25, penalty: 0.05}
  learning_rate: 1.0e-4
  n_steps: 64
  batch_size: 1024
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

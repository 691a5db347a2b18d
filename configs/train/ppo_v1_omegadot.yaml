# TVCAttitude-v1, issue 20's fourth design: the agent sets how far indi-ft trusts its angular
# acceleration sensor, not what it commands. PPO's three actions a set the gain 1 + 0.9 a (per
# body axis, 0.1 to 1.9) at which indi-ft (INDI, roll-capable assignment, onboard fault
# detection and cutoff) reads the measured angular acceleration before it computes the gimbal
# and cutoff commands (residual target: omega_dot_gain, train.terms.ResidualBase.act). INDI
# feeds that measurement back at unit gain, so gyro noise goes straight into the gimbals; a
# lower gain rejects the noise but holds a stuck nozzle worse, so the agent (its last 4
# observations) has to learn when to trust the sensor. Not told of any fault. The reward leans
# on the envelope shaping (1.0 per step outside the 2 % band or the off-axis limit after 4 s;
# tracking weight 0.3 at a 0.25 deg scale): with the tracking term at full weight the agent
# bought a faster rise with the band's precision. Exploration: gSDE noise drawn once per
# rollout (sde_sample_freq -1), so that a gain is tried for 64 steps, not one: the effect of a
# gain on the loop shows over many steps. Checkpoints chosen on v1_validation. Floats as 1.0e-3.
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
  residual: {base: indi-ft, target: omega_dot_gain, scale: 0.9, penalty: 0.0}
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

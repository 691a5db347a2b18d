algo: ppo
env_id: spaceplane_env/TVCAttitude-v1
seed: 0
config_file: configs/train/ppo_v1_omegadot.yaml
command: python -m train.train --algo ppo --env spaceplane_env/TVCAttitude-v1 --config
  configs/train/ppo_v1_omegadot.yaml --seed 0 --total-timesteps 1000000 --out runs/v1/d2_s0
  --no-progress
hyperparams:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 64
  vec_env: batched
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
  env_kwargs:
    mach:
    - 5.0
    - 20.0
    action_mode: gimbal_cutoff
    allocation: roll-tvc
    config:
      reward:
        angle_scale_deg: 0.25
        w_track: 0.3
        w_effort: 0.01
  train_faults: v1_training
  eval_faults: v1_validation
  eval_selection: success
  eval_grid_mach:
  - 5.0
  - 10.0
  - 15.0
  - 20.0
  eval_grid_seeds:
  - 0
  eval_mach:
  - 5.0
  - 20.0
  eval_freq: 50000
  n_eval_episodes: 16
  torch_threads: 1
  action_noise: null
  residual:
    base: indi-ft
    target: omega_dot_gain
    scale: 0.9
    penalty: 0.0
  shaping:
    weight: 1.0
    after_s: 4.0
    band_fraction: 0.02
    off_axis_deg: 0.4
  frame_stack: 4
  learning_rate: 0.0003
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
  policy_kwargs:
    net_arch:
      pi:
      - 128
      - 128
      vf:
      - 128
      - 128
    log_std_init: -3.0
    activation_fn: tanh
versions:
  python: 3.11.7
  numpy: 2.4.6
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
status: done
timesteps_done: 1003520
wall_s: 702.0
learn_wall_s: 700.7
selection:
  rule: success rate, then losses of control, then mean integrated angle error
  grid_episodes: 96
  evaluations: 20
  eval_wall_s_total: 215.9
  best_timesteps: 849728
  best_success_rate: 1.0
  best_mean_int_angle_err_deg_s: 1.1457
  best_loss_of_control: 0

algo: ppo
env_id: spaceplane_env/TVCAttitude-v0
seed: 1
config_file: configs/train/ppo_residual_rolltvc.yaml
command: python -m train.train --algo ppo --env spaceplane_env/TVCAttitude-v0 --config
  configs/train/ppo_residual_rolltvc.yaml --seed 1 --total-timesteps 400000 --out
  runs/ppo_residual_rolltvc/seed1 --no-progress
hyperparams:
  n_timesteps: 400000
  policy: MlpPolicy
  n_envs: 8
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
  env_kwargs:
    mach:
    - 5.0
    - 20.0
    action_mode: gimbal
    allocation: roll-tvc
    config:
      reward:
        angle_scale_deg: 0.5
        w_effort: 0.01
  train_faults: training
  eval_faults: validation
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
  eval_freq: 20000
  n_eval_episodes: 16
  torch_threads: 1
  action_noise: null
  residual:
    base: indi
    scale: 0.25
    penalty: 0.05
  learning_rate: 0.0001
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
  policy_kwargs:
    net_arch:
      pi:
      - 128
      - 128
      vf:
      - 128
      - 128
    log_std_init: -2.0
    activation_fn: tanh
versions:
  python: 3.11.7
  numpy: 2.4.6
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
status: done
timesteps_done: 401408
wall_s: 887.0
learn_wall_s: 886.3
selection:
  rule: success rate, then losses of control, then mean integrated angle error
  grid_episodes: 32
  evaluations: 20
  eval_wall_s_total: 216.0
  best_timesteps: 40000
  best_success_rate: 0.75
  best_mean_int_angle_err_deg_s: 5.5498
  best_loss_of_control: 2

# The current best config (docs/results.md, "Current round") over three seeds, scored on the
# held-out suite as the results table is: python -m train.sweep --config configs/sweep/rolltvc_seeds.yaml
algo: ppo
env: spaceplane_env/TVCAttitude-v0
config: configs/train/ppo_residual_rolltvc.yaml
total_timesteps: 400000
seeds: [0, 1, 2]
grid: {}
overrides: {}
evaluate: {suite: heldout, mach: [5.0, 10.0, 15.0, 20.0], seeds: [0, 1]}

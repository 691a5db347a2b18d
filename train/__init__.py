"""Learning: SB3 training, evaluation and plots (needs the ``rl`` extra: PyTorch and SB3)."""

from spaceplane_env.extras import require

require("torch", "spaceplane_env's training and trained models")
require("stable_baselines3", "spaceplane_env's training and trained models")

# Default configuration of the Gymnasium env spaceplane_env/TVCAttitude-v0 (and its vector env).
# Degrees and seconds here (the edge); the env converts to SI radians. Pass config="path.yaml"
# to gymnasium.make to override any entry; constructor arguments override the file.

# Plant configuration (the plant's own file; it names the engine, mass, mission and aero files).
plant_config: null  # null = the plant's default (configs/vehicle_fssc12_actuators.yaml)

# A Mach range is sampled uniformly per episode and snapped to this grid, so each distinct
# design point is built once and cached (resets then cost no plant build).
mach_grid_step: 0.25

# The commanded manoeuvre. "step": the command jumps by magnitude_deg on one axis at time_s
# (relative to the design point's trim attitude: alpha_ref, beta = 0, bank = 0).
# "random": piecewise-constant commands on all three axes, each segment held for a duration
# drawn uniformly in hold_s and offsets drawn uniformly in +-max_deg (alpha, beta, bank).
task:
  type: step
  axis: alpha
  magnitude_deg: 1.0
  time_s: 0.0
random_task:
  max_deg: [4.0, 2.0, 4.0]
  hold_s: [2.0, 5.0]

# Reward per control step (0.04 s):
#   r = -(w_track * tanh(sum_k (e_k / angle_scale)^2) + w_effort * mean(action^2))
# in [-1, 0], minus termination_penalty on the step that loses control (so that ending an
# episode early never pays: the penalty equals the default episode length in steps).
reward:
  angle_scale_deg: 2.0
  w_track: 0.9
  w_effort: 0.1
  termination_penalty: 250.0

# Loss of control ends the episode (terminated=True); same bounds as spaceplane_env.metrics.
termination:
  angle_error_deg: 10.0
  rate_dps: 20.0

# The fault-aware assignment (fault_aware=True, off by default; also baselines' plant-level
# episodes): an oracle that tells the allocator the engines out and stuck as they strike. With
# fault_shutdown (on by default) a stuck engine is shut down when the healthy gimbals and the
# roll thrusters, kept within (1 - margin) of their ranges, cannot hold the design trim with it
# thrusting (spaceplane_env.allocation.plan_shutdowns, thesis 9.3.2: "the engine could be turned
# off if the disturbing moment is too large to overcome"). The thrust is cut shutdown_delay_s
# after the fault's onset (command latency and tail-off as one step change).
accommodation:
  margin: 0.1
  shutdown_delay_s: 0.2

# TVCAttitude-v1's sensors (v0 reads none of this). The angular acceleration is derived from the
# rate gyro, sampled at every integration substep: a second-order Butterworth low-pass at
# gyro_filter_hz, then a backward difference (spaceplane_env/envs/_sensors.py; group delay
# sqrt(2) / (2 pi f_c) + half a sample: 20 ms at 15 Hz).
sensors:
  gyro_filter_hz: 15.0

# TVCAttitude-v1's engine cutoff (action_mode "gimbal_cutoff"): a cut engine's thrust decays as
# exp(-t / tail_off_tau_s) from the start of the control step that commands it (each step
# holds the mean over the step) and is zero from the first step whose mean falls below
# off_below of nominal; a cut is irreversible within the episode.
engine_cutoff:
  tail_off_tau_s: 0.1
  off_below: 0.01

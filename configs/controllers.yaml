# Design targets of the classic controllers (baselines/). No gain is written here: the gains are
# computed from these targets by baselines/gains.py (docs/controllers.md gives the method).
#
# settling_time_s: 2 % settling time of the IDEAL linear closed loop (continuous time, no
#   actuator limits). The success envelope asks for <= 5 s on the real plant (thesis 9.2: "after
#   about 5 seconds the commanded angles are reached"); the design target keeps a margin for the
#   0.04 s sample-and-hold, the INDI one-step measurement lag and gimbal saturation.
ndi:
  settling_time_s: 3.0
  damping: 1.0            # critically damped error dynamics: no overshoot by design
ndi_tss:
  settling_time_s: 3.0
  time_scale_ratio: 4.0   # inner (rate) bandwidth / outer (angle) bandwidth
indi:
  settling_time_s: 3.0
  time_scale_ratio: 4.0
lqr:
  # Bryson's rule (eq. D.7): largest allowed deviations; inputs' largest values are the
  # allocator's moment authority (eta = 1). The ratio rate_max / angle_max [1/s] is the
  # cheap-control limit of the slowest closed-loop pole, so it must exceed 4 / settling_time_s.
  bryson:
    angle_max_deg: 1.0
    rate_max_degps: 2.0
  settling_time_s: 3.0    # R scaled per channel until the linear closed loop settles in this
mf_lqr:
  bryson:
    angle_max_deg: 1.0
    rate_max_degps: 2.0
  settling_time_s: 3.0
# The fault-aware accommodation of a stuck engine (margin, shutdown delay) is the env's:
# configs/env_default.yaml, "accommodation".
# Success envelope of a step response (spaceplane_env.metrics.SuccessEnvelope); the FESTIP
# envelope of the thesis's Fig. 2.2 is not printed, these numbers restate its text (9.1, 9.2).
envelope:
  settling_time_s: 5.0
  overshoot_max: 0.2
  undershoot_max: 0.1
  off_axis_deg: 0.5
  settling_band: 0.02
  loss_of_control:
    angle_error_deg: 10.0
    rate_degps: 20.0
# Onboard fault detection (baselines/fdi.py, TVCAttitude-v1's sensors): a stuck nozzle is a
# gimbal more than stuck_residual_deg from its command that moves less than stationary_deg per
# step, for stuck_steps steps; an engine out is a thrust sensor below out_below of nominal for
# out_steps steps; a thrust deviation is one off nominal by more than `deviation`; the moment
# residual alarm is the low-passed (residual_tau_s) INDI residual above residual_fraction of
# the authority's angular acceleration for residual_steps steps.
fdi:
  stuck_residual_deg: 0.2
  stationary_deg: 0.01
  stuck_steps: 3
  out_below: 0.3
  out_steps: 2
  deviation: 0.05
  deviation_steps: 3
  residual_tau_s: 0.2
  residual_fraction: 0.3
  residual_steps: 5
  # a detected stuck engine is cut when the healthy actuators, kept this fraction of their
  # ranges from the limits, cannot hold the trim with it (wider than the oracle's 0.1)
  shutdown_margin: 0.2
# Adaptive INDI (aindi; baselines/controllers.py, AdaptiveIndiController): the INDI gains of
# `indi` above; the angular acceleration and the actuator feedback both through a second-order
# Butterworth at filter_hz (at the 0.04 s control step); normalised LMS of the control
# effectiveness per axis with step mu, kept in [g_min, g_max], adapting only on moment
# increments above a_min_radps2 (through the inverse inertia).
aindi:
  filter_hz: 4.0
  mu: 0.05
  g_min: 0.3
  g_max: 2.0
  a_min_radps2: 1.0e-4
# LQI (lqi, mf-lqi): the LQR designs of `lqr` and `mf_lqr` with the angle errors' integrals
# added to the state, weighted by Bryson's rule at angle_max_deg x integral_time_s; an axis
# integrates while its error is within integrate_within_deg (the steady error of a model
# mismatch, not a step's transient).
lqi:
  integral_time_s: 0.8
  integrate_within_deg: 0.4

# Validation fault suite: what train.train's EvalCallback flies to pick best_model.zip. It is
# neither the training suite (training.yaml) nor the held-out suite (heldout.yaml), so the
# held-out success rates of a best checkpoint are not selected on the suite they are scored on.
# Same kinds of fault as the held-out suite, at other levels and onsets:
# - each engine out, but from t = 0.5 s (held-out: t = 0; training: t = 1 s);
# - stuck nozzles at (3, 3) and (-3, 4) deg (held-out: (4, 4) on every engine; training:
#   (2, 2), (-2, 3), (3, -2), (0, 0)), one per engine;
# - thrust -15 % on all engines (held-out -20 %; training -10 % and +15 %);
# - angular-acceleration noise 0.7 deg/s^2 (held-out 1; training 0.5).
# Eight scenarios, so n_eval_episodes = 16 flies each twice (Mach drawn per episode).
# Angles in degrees, times in seconds, engines 1 (upper), 2, 3 (lower).
name: validation
description: engine outs at 0.5 s, stuck at (3, 3) / (-3, 4) deg, thrust -15 %, omega-dot noise 0.7
scenarios:
  - name: engine_1_out_0.5s
    faults: [{type: engine_out, engine: 1, onset_s: 0.5}]
  - name: engine_2_out_0.5s
    faults: [{type: engine_out, engine: 2, onset_s: 0.5}]
  - name: engine_3_out_0.5s
    faults: [{type: engine_out, engine: 3, onset_s: 0.5}]
  - name: engine_1_stuck_3_3
    faults: [{type: stuck_nozzle, engine: 1, eps_deg: 3.0, psi_deg: 3.0}]
  - name: engine_2_stuck_-3_4
    faults: [{type: stuck_nozzle, engine: 2, eps_deg: -3.0, psi_deg: 4.0}]
  - name: engine_3_stuck_3_3
    faults: [{type: stuck_nozzle, engine: 3, eps_deg: 3.0, psi_deg: 3.0}]
  - name: thrust_-15pct
    faults: [{type: thrust_deviation, scale: 0.85}]
  - name: omega_dot_noise_0.7
    faults: [{type: sensor_noise, signal: angular_acceleration, std: 0.7}]

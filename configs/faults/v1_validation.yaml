# TVCAttitude-v1's validation suite (what training selects its best checkpoint on): the kinds
# of v1_training.yaml (every generator), fewer copies, another seed. Neither the training nor
# the held-out suite.
# Angles in degrees, times in seconds, engines 1 (upper), 2, 3 (lower).
name: v1_validation
description: in-episode stuck nozzles, engine outs, thrust deviations, combined faults
seed: 192
scenarios:
  - name: nominal
    faults: []
generate:
  - name: stuck_any
    count: 9
    faults:
      - {type: stuck_nozzle, engine: {choice: [1, 2, 3]}, eps_deg: {uniform: [-4.0, 4.0]},
         psi_deg: {uniform: [-4.0, 4.0]}, onset_s: {uniform: [0.0, 6.0]}}
  - name: out_any
    count: 3
    faults:
      - {type: engine_out, engine: {choice: [1, 2, 3]}, onset_s: {uniform: [0.0, 6.0]}}
  - name: stuck_and_thrust
    count: 3
    faults:
      - {type: stuck_nozzle, engine: {choice: [1, 2, 3]}, eps_deg: {uniform: [-4.0, 4.0]},
         psi_deg: {uniform: [-4.0, 4.0]}, onset_s: {uniform: [0.0, 6.0]}}
      - {type: thrust_deviation, scale: {uniform: [0.85, 1.15]}}
  - name: thrust_one_engine
    count: 2
    faults:
      - {type: thrust_deviation, engine: {choice: [1, 2, 3]}, scale: {uniform: [0.75, 1.2]},
         onset_s: {uniform: [0.0, 6.0]}}
  - name: out_and_gyro_noise
    count: 3
    faults:
      - {type: engine_out, engine: {choice: [1, 2, 3]}, onset_s: {uniform: [0.0, 6.0]}}
      - {type: sensor_noise, signal: rates, std: {uniform: [0.005, 0.05]}}
  - name: gyro_noise
    count: 2
    faults:
      - {type: sensor_noise, signal: rates, std: {uniform: [0.005, 0.05]}}
  - name: gimbal_dynamics
    count: 1
    faults:
      - {type: gimbal_dynamics, rate_limit_dps: {uniform: [10.0, 40.0]},
         lag_s: {uniform: [0.0, 0.05]}}

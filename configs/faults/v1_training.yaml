# TVCAttitude-v1's training suite: faults that strike within the episode (onsets 0-6 s), stuck
# angles anywhere within the +-4 deg gimbal limits, thrust deviations of single engines, and
# combined faults. Generated once at load time from `seed` (spaceplane_env.faults: generate),
# so the suite is a fixed list of scenarios; one is drawn per episode (weights shared among a
# generator's copies). Different seed and ranges from v1_validation.yaml and v1_heldout.yaml.
# Angles in degrees, times in seconds, engines 1 (upper), 2, 3 (lower).
name: v1_training
description: in-episode stuck nozzles anywhere, engine outs, thrust deviations, combined faults
seed: 191
scenarios:
  - name: nominal
    weight: 2.0
    faults: []
generate:
  - name: stuck_any
    count: 60
    weight: 3.0
    faults:
      - {type: stuck_nozzle, engine: {choice: [1, 2, 3]}, eps_deg: {uniform: [-4.0, 4.0]},
         psi_deg: {uniform: [-4.0, 4.0]}, onset_s: {uniform: [0.0, 6.0]}}
  - name: out_any
    count: 30
    weight: 1.5
    faults:
      - {type: engine_out, engine: {choice: [1, 2, 3]}, onset_s: {uniform: [0.0, 6.0]}}
  - name: thrust_one_engine
    count: 30
    weight: 1.0
    faults:
      - {type: thrust_deviation, engine: {choice: [1, 2, 3]}, scale: {uniform: [0.75, 1.2]},
         onset_s: {uniform: [0.0, 6.0]}}
  - name: stuck_and_thrust
    count: 30
    weight: 1.0
    faults:
      - {type: stuck_nozzle, engine: {choice: [1, 2, 3]}, eps_deg: {uniform: [-4.0, 4.0]},
         psi_deg: {uniform: [-4.0, 4.0]}, onset_s: {uniform: [0.0, 6.0]}}
      - {type: thrust_deviation, scale: {uniform: [0.85, 1.15]}}
  - name: out_and_gyro_noise
    count: 20
    weight: 0.5
    faults:
      - {type: engine_out, engine: {choice: [1, 2, 3]}, onset_s: {uniform: [0.0, 6.0]}}
      - {type: sensor_noise, signal: rates, std: {uniform: [0.005, 0.05]}}
  - name: gyro_noise
    count: 10
    weight: 0.5
    faults:
      - {type: sensor_noise, signal: rates, std: {uniform: [0.005, 0.05]}}
  - name: gimbal_dynamics
    count: 10
    weight: 0.5
    faults:
      - {type: gimbal_dynamics, rate_limit_dps: {uniform: [10.0, 40.0]},
         lag_s: {uniform: [0.0, 0.05]}}

# TVCAttitude-v1's held-out suite (evaluation only): every engine stuck at the four corners of
# its gimbal range (+-4, +-4) deg striking at 2 s, each engine out at 3 s, stuck nozzles
# anywhere with onsets 0-6 s, thrust -20 %/+20 % on one engine, and combined faults (stuck +
# thrust -20 % on all, engine out + gyro noise). Generated from its own seed.
# Angles in degrees, times in seconds, engines 1 (upper), 2, 3 (lower).
name: v1_heldout
description: stuck corners and anywhere, in-episode engine outs, thrust +-20 %, combined faults
seed: 193
scenarios:
  - {name: engine_1_stuck_4_4@2, faults: [{type: stuck_nozzle, engine: 1, eps_deg: 4, psi_deg: 4, onset_s: 2.0}]}
  - {name: engine_1_stuck_-4_4@2, faults: [{type: stuck_nozzle, engine: 1, eps_deg: -4, psi_deg: 4, onset_s: 2.0}]}
  - {name: engine_1_stuck_4_-4@2, faults: [{type: stuck_nozzle, engine: 1, eps_deg: 4, psi_deg: -4, onset_s: 2.0}]}
  - {name: engine_1_stuck_-4_-4@2, faults: [{type: stuck_nozzle, engine: 1, eps_deg: -4, psi_deg: -4, onset_s: 2.0}]}
  - {name: engine_2_stuck_4_4@2, faults: [{type: stuck_nozzle, engine: 2, eps_deg: 4, psi_deg: 4, onset_s: 2.0}]}
  - {name: engine_2_stuck_-4_4@2, faults: [{type: stuck_nozzle, engine: 2, eps_deg: -4, psi_deg: 4, onset_s: 2.0}]}
  - {name: engine_2_stuck_4_-4@2, faults: [{type: stuck_nozzle, engine: 2, eps_deg: 4, psi_deg: -4, onset_s: 2.0}]}
  - {name: engine_2_stuck_-4_-4@2, faults: [{type: stuck_nozzle, engine: 2, eps_deg: -4, psi_deg: -4, onset_s: 2.0}]}
  - {name: engine_3_stuck_4_4@2, faults: [{type: stuck_nozzle, engine: 3, eps_deg: 4, psi_deg: 4, onset_s: 2.0}]}
  - {name: engine_3_stuck_-4_4@2, faults: [{type: stuck_nozzle, engine: 3, eps_deg: -4, psi_deg: 4, onset_s: 2.0}]}
  - {name: engine_3_stuck_4_-4@2, faults: [{type: stuck_nozzle, engine: 3, eps_deg: 4, psi_deg: -4, onset_s: 2.0}]}
  - {name: engine_3_stuck_-4_-4@2, faults: [{type: stuck_nozzle, engine: 3, eps_deg: -4, psi_deg: -4, onset_s: 2.0}]}
  - {name: engine_1_out@3, faults: [{type: engine_out, engine: 1, onset_s: 3.0}]}
  - {name: engine_2_out@3, faults: [{type: engine_out, engine: 2, onset_s: 3.0}]}
  - {name: engine_3_out@3, faults: [{type: engine_out, engine: 3, onset_s: 3.0}]}
generate:
  - name: stuck_any
    count: 12
    faults:
      - {type: stuck_nozzle, engine: {choice: [1, 2, 3]}, eps_deg: {uniform: [-4.0, 4.0]},
         psi_deg: {uniform: [-4.0, 4.0]}, onset_s: {uniform: [0.0, 6.0]}}
  - name: thrust_one_engine_-20pct
    count: 3
    faults:
      - {type: thrust_deviation, engine: {choice: [1, 2, 3]}, scale: 0.8,
         onset_s: {uniform: [0.0, 6.0]}}
  - name: thrust_one_engine_+20pct
    count: 3
    faults:
      - {type: thrust_deviation, engine: {choice: [1, 2, 3]}, scale: 1.2,
         onset_s: {uniform: [0.0, 6.0]}}
  - name: stuck_and_thrust_-20pct
    count: 3
    faults:
      - {type: stuck_nozzle, engine: {choice: [1, 2, 3]}, eps_deg: {uniform: [-4.0, 4.0]},
         psi_deg: {uniform: [-4.0, 4.0]}, onset_s: {uniform: [0.0, 6.0]}}
      - {type: thrust_deviation, scale: 0.8}
  - name: out_and_gyro_noise
    count: 3
    faults:
      - {type: engine_out, engine: {choice: [1, 2, 3]}, onset_s: {uniform: [0.0, 6.0]}}
      - {type: sensor_noise, signal: rates, std: 0.03}

# A small valid experiment for the config/CLI tests: the paper's arm (Section V) with the
# repetitive controller, a short run. Paths are relative to this file.
name: valid_2link
robot:
  urdf: ../../../robots/uemura_2link.urdf
  tip_frame: tip
  gravity: [0, -9.81, 0]
  damping: [0, 0]
surface: {type: plane, point: [-0.2, 0, 0], normal: [1, 0, 0]}
impact: {restitution: 0.5}
reference:
  type: cubic
  period: 1.0
  overrun: 0.3
  impact_point: [-0.2, -0.3, 0]
  impact_velocity: [-0.6, 0, 0]
  q_seed: [-1.4, -1.7]
  phi_hat: exact
controller: {type: repetitive, kv: [5, 2], kp: [25, 4], alpha: 5, beta: 1}
initial: {dq: [0.1, 0.1], ddq: [0.5, 1.0]}
sim: {duration: 0.5, control_rate: 1000, substeps: 1}

# Arm zoo: the example-robot-data arm 'ur5' strikes a table (normal up) once per second under
# the repetitive controller (32)-(33), with nothing tuned by hand:
# - gains: auto: kv, kp, alpha and a per-joint beta derived from the arm's inertia along the
#   reference, the control period and the restitution (docs/gains.md);
# - sim.control_rate: auto: the lowest rate (1 to 10 kHz) at which that rule gets its full
#   bandwidth (docs/gains.md);
# - robot.damping omitted: the URDF's <dynamics damping> as written;
# - q_seed: a posture chosen by a seeded random search inside the joint limits for a
#   well-conditioned tip Jacobian and weak inertia coupling; the surface passes through the
#   tip there, the reference strikes it at 0.3 m/s along its normal;
# - initial: a 0.05 rad error on every joint (alternating signs; or a small move off the
#   surface when that starts the tip inside it).
# Results over 15 s: configs/zoo/README.md.
name: zoo_ur5
robot:
  example_robot_data: ur5
  gravity: [0.0, 0.0, -9.81]
surface:
  type: plane
  point: [0.4460993847, 0.1343183256, 0.1832965092]
  normal: [0.0, 0.0, 1.0]
impact: {restitution: 0.5}
reference:
  type: cubic
  period: 1.0
  overrun: 0.3
  impact_point: [0.4460993847, 0.1343183256, 0.1832965092]
  impact_velocity: [-0.0, -0.0, -0.3]
  q_seed: [3.5624, -1.881, -1.7827, 2.9902, -2.2167, -3.8489]
  phi_hat: exact
controller: {type: repetitive, gains: auto}
initial:
  dq: [-0.05, 0.05, -0.05, 0.05, -0.05, 0.05]
  ddq: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
sim: {duration: 15.0, control_rate: auto, substeps: 1}

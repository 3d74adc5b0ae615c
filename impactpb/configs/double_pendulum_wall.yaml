# example-robot-data's double pendulum hammers a vertical wall once per second under the
# repetitive controller (32)-(33): the paper's Section V setting (a planar 2-link arm, a
# wall, gravity in the plane of motion) on a different, much lighter arm. Everything here
# is a choice; each value carries its reason.
name: double_pendulum_wall
robot:
  # Both joints turn about x: the pendulum moves in the y-z plane, its tip stays at
  # x = 0.0290872 m. Joint 1 is at (0.0061, 0, 0.035) m, joint 2 0.1 m further along link 1,
  # and the tip frame `tip` 0.22 m further along link 2; q = (0, 0) points straight up and
  # q1 > 0 swings the tip towards -y. Masses 0.27 and 0.33 kg.
  example_robot_data: double_pendulum
  tip_frame: tip
  gravity: [0.0, 0.0, -9.81]               # choice: in the plane of motion, as the paper's harder case
  damping: [0.05, 0.05]                    # choice: the URDF's own viscous damping [N·m·s/rad], kept
# Choice: a wall parallel to the x-z plane 0.12 m to the side of joint 1 (f = y + 0.12);
# link 1 is only 0.1 m long, so the elbow never reaches it.
surface: {type: plane, point: [0.0, -0.12, 0.0], normal: [0.0, 1.0, 0.0]}
impact: {restitution: 0.5}                 # choice: the paper's reflection coefficient
reference:
  type: cubic                              # the Section V cubic, (10)-(12) satisfied
  period: 1.0                              # choice: Td = 1 s, as paper_2link
  overrun: 0.3                             # choice: Ts = 0.3 s, ample: the cycles stay within 1.0-1.13 s
  # Choice: the blow 0.175 m below joint 1 (x = 0.0290872 m is the pendulum's plane).
  impact_point: [0.0290872, -0.12, -0.14]
  # Choice: 0.4 m/s into the wall (>= 0.3 m/s): the tip then swings 0.077 m out from the
  # wall in each cycle (a real stroke for a 0.32 m arm) and leaves it at 0.2 m/s.
  # c_wmax = 2.24, c_v = 5.86 1/s (paper_2link: 1.97, 5.09).
  impact_velocity: [0.0, -0.4, 0.0]
  # Choice: the branch with link 1 raised towards the wall and link 2 hanging down
  # (q = (1.13, 1.88) rad at the blow); the other branch (q2 < 0) has c_wmax = 3.0 and
  # c_v = 9.1 1/s. Smallest singular value of J 0.07 m/rad (the 0.1 m link 1).
  q_seed: [2.0, 1.0]
  phi_hat: exact                           # choice: Phi_hat = Phi(q_r(Td)) as in the paper
controller:
  type: repetitive
  # Choice: the paper's design scaled to this arm. diag M = (0.0066, 0.0046) kg m^2 at the
  # blow (the paper's arm: 0.25, 0.025): kp gives both joints ~15 rad/s (the paper:
  # 10-13 rad/s) and kv a damping ratio of 1.5. Like the paper's gains these are
  # deliberately soft: they cannot hold the arm against its gravity torques (up to 0.7 and
  # 0.26 N·m; PD alone leaves 0.34 rad of error), so the learned feedforward must do it.
  kv: [0.3, 0.2]
  kp: [1.5, 1.0]
  alpha: 5.0                               # choice: the paper's alpha [1/s]
  # Choice: the paper's beta = 1 N·m·s/rad scaled down with the inertia (learning factor
  # 1 - beta*alpha/kp = 0.5 and 0.25 for slow errors; kv > alpha*M + beta/2 holds).
  beta: 0.15
initial:
  # Choice: 0.2 rad on both joints and ddq = 0 (q'(0) = q_r'(0)): the tip starts 0.08 m
  # from the wall.
  dq: [0.2, 0.2]
  ddq: [0.0, 0.0]
sim: {duration: 20.0, control_rate: 1000, substeps: 1}   # choice: 1 kHz digital control, RK4

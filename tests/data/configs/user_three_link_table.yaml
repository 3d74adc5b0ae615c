# A user's own arm: the 3-joint yaw-pitch-pitch arm of tests/data/three_link_arm.urdf (a
# URDF outside robots/, loaded by path) hammers a table once per second under the
# repetitive controller (32)-(33). Paths are relative to this file. Everything here is a
# choice; each value carries its reason.
name: user_three_link_table
robot:
  urdf: ../three_link_arm.urdf             # links 0.30 / 0.35 / 0.30 m, 2.0 / 1.5 / 1.0 kg
  tip_frame: tool                          # the end of link 3
  gravity: [0.0, 0.0, -9.81]               # choice: the arm stands upright
  damping: [0.0, 0.1, 0.05]                # choice: the URDF's own <dynamics damping>, kept [N·m·s/rad]
# Choice: a table whose top is level with joint 1 (z = 0.1 m; the arm's base is let into
# it), f = z - 0.1.
surface: {type: plane, point: [0.0, 0.0, 0.1], normal: [0.0, 0.0, 1.0]}
impact: {restitution: 0.4}                 # choice: a steel tool on a hardwood table top
reference:
  type: cubic                              # the Section V cubic, (10)-(12) satisfied
  period: 1.0                              # choice: Td = 1 s, one blow per second
  overrun: 0.3                             # choice: Ts = 0.3 s, ample: the cycles stay within 0.95-1.0 s
  # Choice: 0.41 m out from the base axis, off the x axis (joint 1 turns 0.245 rad), so
  # all three joints take part.
  impact_point: [0.4, 0.1, 0.1]
  # Choice: a vertical 0.5 m/s blow (>= 0.3 m/s); the tool then rises 0.093 m from the
  # table in each cycle and leaves it at 0.2 m/s (e = 0.4). c_wmax = 2.84, c_v = 7.56 1/s.
  impact_velocity: [0.0, 0.0, -0.5]
  # Choice: elbow up, link 2 about horizontal and link 3 pointing down at the table
  # (q = (0.245, 0.019, 1.343) rad at the blow; smallest singular value of J 0.18 m/rad).
  q_seed: [0.25, 0.8, 1.0]
  phi_hat: exact                           # choice: Phi_hat = Phi(q_r(Td)) as in the paper
controller:
  type: repetitive
  # Choice: passivity PD gains for diag M = (0.21, 0.24, 0.030) kg m^2 at the blow:
  # 15-20 rad/s on joints 1-2 (damping ratios 1.1, 1.4) and 41 rad/s on the light joint 3
  # (ratio 1.6). They are soft next to the 6.3 N·m of gravity torque on joint 2: PD alone
  # leaves 0.069 rad of error and lands every blow 49 ms early (0.951 s). Early blows reach
  # phases no earlier cycle reached, where (33) gives u = 0, so the learning creeps up on
  # Td rather than converging geometrically (0.9984 s after 20 cycles), yet the error over
  # the last 5 s is down to 0.0044 rad.
  kv: [7.0, 14.0, 4.0]
  kp: [50.0, 100.0, 50.0]
  # Choice: learning factor per cycle about |1 - beta*alpha/kp_j| = 0.4, 0.7, 0.4 for slow
  # errors, and kv_j > alpha*M_jj + beta/2 keeps the fast errors from growing (the linear
  # form of Kv - c13 - beta > 0 in eq. (35)). At 1 kHz the sampled update (33) lets its
  # fastest (Nyquist) mode grow by about 1 + beta*dt/(2*lambda_min(M)) = 1.04 per cycle
  # (lambda_min(M) = 0.022 kg m^2): harmless over 20 cycles.
  alpha: 20.0
  beta: 1.5
initial:
  # Choice: 0.1 rad on each joint and ddq = 0 (q'(0) = q_r'(0)): the tool starts 0.053 m
  # above the table.
  dq: [0.1, -0.1, -0.1]
  ddq: [0.0, 0.0, 0.0]
sim: {duration: 20.0, control_rate: 1000, substeps: 1}   # choice: 1 kHz digital control, RK4

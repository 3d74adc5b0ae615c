# A UR5 bolted to a table hammers the table top once per second under the repetitive
# controller (32)-(33). Everything here is a choice (the paper's example is a planar 2-link
# arm); each value carries its reason.
name: ur5_hammer_table
robot:
  example_robot_data: ur5                  # Universal Robots UR5, n = 6, from example-robot-data
  tip_frame: tool0                         # the tool flange: the point that strikes
  gravity: [0.0, 0.0, -9.81]               # choice: the real arm, standing upright
  damping: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # choice: D = 0; the UR5 URDF carries no joint damping either
# Choice: the table the arm is bolted to, its top in the base plane z = 0 (f = z).
surface: {type: plane, point: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0]}
impact: {restitution: 0.4}                 # choice: a steel tool on a hardwood table top
reference:
  type: cubic                              # the Section V cubic, (10)-(12) satisfied
  period: 1.0                              # choice: Td = 1 s, one blow per second
  overrun: 0.3                             # choice: Ts = 0.3 s, ample: the cycles stay within 0.988-1.0 s
  # Choice: 0.3 m in front of the base, at y = 0.11 m where tool0 sits for a zero pan angle
  # (the UR5's shoulder and elbow offsets). Gravity pulls the tool towards the table, so
  # the PD's sag makes the blows early, and an early blow reaches phases no earlier cycle
  # reached, where (33) gives u = 0: the learning then creeps up on Td. Close to the base
  # the shoulder carries little gravity torque (19 N·m) and the PD-only blows are only
  # 12 ms early (0.988 s); at x = 0.55 m they are 85 ms early (0.915 s), the first blows
  # chatter and the error after 20 s is 0.0087 rad instead of 0.0063 rad.
  impact_point: [0.3, 0.11, 0.0]
  # Choice: a vertical 0.5 m/s blow (>= 0.3 m/s); the tool then rises 0.109 m from the
  # table in each cycle (a real stroke) and leaves it at 0.2 m/s (e = 0.4).
  # c_wmax = 1.52, c_v = 6.94 1/s.
  impact_velocity: [0.0, 0.0, -0.5]
  # Choice: tool pointing down, elbow up, wrist 2 at -pi/2: the usual UR "over the table"
  # posture, far from the wrist and elbow singularities (smallest singular value of J 0.23 m/rad).
  q_seed: [0.0, -1.5, 2.5, -2.57, -1.57, 0.0]
  phi_hat: exact                           # choice: Phi_hat = Phi(q_r(Td)) as in the paper
controller:
  type: repetitive
  # Choice: passivity PD gains scaled to the UR5's inertia at the impact posture,
  # diag M = [0.82, 1.49, 0.84, 0.24, 0.25, 0.017] kg m^2, with a floor on the wrist.
  # Shoulder pan, shoulder lift, elbow: kp = 500 N·m/rad (about 18-25 rad/s, damping ratios 1.2-2.0), so
  # that the gravity sag (0.04 rad on the shoulder) and with it the early arrival stay
  # small (kp = 250: 0.0086 rad after 20 s instead of 0.0063 rad). The wrist is
  # stiffer than its inertia alone asks for (kp = 400, 400, 200; damping ratios 1.0-1.6)
  # because beta and alpha are one scalar for all joints: the learning factor per cycle is
  # about |1 - beta*alpha/kp_j| for slow errors (0.5 on the shoulder, -0.2 on wrist 3, all
  # inside (-1, 1)), and kv_j > alpha*M_jj + beta/2 keeps the fast errors from growing
  # (the linear form of Kv - c13 - beta > 0 in eq. (35)); kv = 6 on wrist 3 is that bound
  # with margin.
  kv: [80.0, 100.0, 50.0, 20.0, 20.0, 6.0]
  kp: [500.0, 500.0, 500.0, 400.0, 400.0, 200.0]
  alpha: 40.0                              # choice: weight of dq in (33); beta*alpha = 240 N·m/rad
  beta: 6.0                                # choice: learning gain; see sim.control_rate
initial:
  # Choice: 0.1 rad on the big joints, less on the light wrist (whose learned feedforward
  # keeps what the first violent cycles teach it: an initial 0.1 rad on wrist 3 leaves
  # 24 N·m spikes at every blow). The tool starts 0.058 m above the table; ddq = 0: q'(0) = q_r'(0).
  dq: [0.1, -0.1, -0.1, -0.05, 0.05, 0.02]
  ddq: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
# Choice: a 4 kHz digital controller. Eq. (33) sampled literally on the control ticks
# (controller.update: literal) learns from the error at the same tick as the feedforward it
# corrects, one tick after that feedforward acted, so its fastest (Nyquist) mode grows by
# about 1 + beta*dt / (2*lambda_min(M)) per cycle; lambda_min(M) = 0.017 kg m^2 (wrist 3).
# At 1 kHz a beta large enough to learn the shoulder makes that mode grow ~20 % per cycle;
# at 4 kHz with beta = 6 it is ~4.5 % (the literal run diverges after 268 s). The default
# update (causal) damps that mode instead: 1 - beta*dt / (2*lambda_min(M)) per cycle.
sim: {duration: 20.0, control_rate: 4000, substeps: 1}

# A Franka Emika Panda strikes the side of a ball once per second under the repetitive
# controller (32)-(33). Everything here is a choice (the paper's example is a planar 2-link
# arm); each value carries its reason.
name: panda_strike_sphere
robot:
  example_robot_data: panda                # Franka Emika Panda from example-robot-data
  tip_frame: panda_hand_tcp                # the tool centre point between the fingers
  # Choice: the two finger joints locked at 0 (closed), n = 7: the fingers carry no load.
  locked_joints: [panda_finger_joint1, panda_finger_joint2]
  gravity: [0.0, 0.0, -9.81]               # choice: the real arm, standing upright
  # Choice: the URDF's own viscous damping, 0.003 N·m·s/rad per joint (negligible next to kv).
  damping: [0.003, 0.003, 0.003, 0.003, 0.003, 0.003, 0.003]
# Choice: a 0.4 m ball, centre 0.69 m in front of the base and 0.41 m up, struck from the
# robot's side (a sphere, not a table: the normal at the blow is not vertical).
surface: {type: sphere, center: [0.692, 0.0, 0.406], radius: 0.2}
impact: {restitution: 0.5}                 # choice: a moderately lively ball, as the paper's 0.5
reference:
  type: cubic                              # the Section V cubic, (10)-(12) satisfied
  period: 1.0                              # choice: Td = 1 s, one blow per second
  overrun: 0.3                             # choice: Ts = 0.3 s, ample: the cycles stay within 1.0-1.06 s
  # Choice: the point of the ball whose outward normal is (-0.96, 0, -0.28), 16 degrees below
  # its equator. The PD's gravity sag lowers the hand, i.e. moves it away from this
  # surface, so the blows come late (PD only: 1.06 s) and every cycle covers the phases
  # the next one needs. Hit on the top instead, the sag makes every blow early: each cycle
  # then reaches phases no earlier cycle reached, where (33) gives u = 0, and the learning
  # creeps up on Td (top of the ball, same gains: the first blows chatter and the error
  # over the last 5 s is 0.011 rad instead of 0.004 rad).
  impact_point: [0.5, 0.0, 0.35]
  # Choice: a 0.4 m/s blow along the normal (>= 0.3 m/s). The hand then swings 0.076 m away
  # from the ball in each cycle and leaves it at 0.2 m/s (e = 0.5); 0.4 rather than 0.5 m/s
  # keeps the reference joint speeds on [0, Td] within the Panda's limits (the fastest is
  # joint 6 right after the blow, 2.28 of 2.61 rad/s).
  # c_wmax = 3.06, c_v = 5.21 1/s.
  impact_velocity: [0.384, 0.0, 0.112]
  # Choice: the hand pointing down, elbow bent, wrist flexed forward (joint 6 at 1.87 rad):
  # far from singularities (smallest singular value of J 0.30 m/rad) and from the limits.
  q_seed: [0.0, 0.2, 0.0, -1.9, 0.0, 2.1, 0.785]
  phi_hat: exact                           # choice: Phi_hat = Phi(q_r(Td)) as in the paper
controller:
  type: repetitive
  # Choice: passivity PD gains. The inertia at the impact posture spans 300:1,
  # diag M = [1.25, 2.04, 1.31, 1.00, 0.035, 0.054, 0.0067] kg m^2, while beta and alpha are
  # one scalar for all joints: the learning factor per cycle is about |1 - beta*alpha/kp_j|
  # for slow errors, so kp is the same on every joint (600 N·m/rad: 17-25 rad/s on the
  # heavy joints, factor 0.8 for all), and kv_j > alpha*M_jj + beta/2 keeps the fast errors
  # from growing (the linear form of Kv - c13 - beta > 0 in eq. (35)). kv = 60-100 gives
  # damping ratios 1.1-1.4 on the heavy joints, kv = 8, 8, 3 gives 0.7-0.9 on the wrist.
  kv: [60.0, 100.0, 60.0, 60.0, 8.0, 8.0, 3.0]
  kp: [600.0, 600.0, 600.0, 600.0, 600.0, 600.0, 600.0]
  alpha: 40.0                              # choice: weight of dq in (33); beta*alpha = 120 N·m/rad
  beta: 3.0                                # choice: learning gain; see sim.control_rate
  # Choice: the zero-phase Gaussian Q-filter at 20 Hz on the learned feedforward. Joints 1
  # and 3 are nearly aligned (M13 = 1.26 kg m^2 next to M11 = 1.25, M33 = 1.31), so alpha*M
  # couples them by ~50 N·m·s/rad, more than kv: Kv - alpha*M - beta/2 is indefinite (the
  # linear form of eq. (35) fails, smallest eigenvalue -43) and a ~5 Hz mode of the two
  # joints grows ~0.7 % per cycle under any sampling of (33) (max |dq| 0.0013 rad at 150 s,
  # 0.022 rad at 600 s without the filter). Learning only below 20 Hz stops it (5e-5 rad
  # over the last 100 s of 600 s) at no cost at 20 s (0.0038 rad; 0.0039 without it). The
  # filter pads both ends of the cycle by even reflection (impactpb/control/qfilter.py), so it
  # never amplifies: on MuJoCo's soft contact, whose 2-5 ms episode opens each cycle, the
  # learning converges too (0.0038-0.0062 rad over the last 5 s at 0.5-5 ms).
  filter: gaussian
  filter_cutoff: 20.0
initial:
  # Choice: 0.05-0.1 rad on the heavy joints, 0.02 rad on the wrist (600 × 0.02 = 12 N·m,
  # the wrist's torque limit). The hand starts 0.082 m from the ball; ddq = 0: q'(0) = q_r'(0).
  dq: [0.05, 0.1, 0.05, -0.1, 0.02, -0.02, 0.02]
  ddq: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
# Choice: a 5 kHz digital controller. Eq. (33) sampled literally on the control ticks
# (controller.update: literal) learns from the error at the same tick as the feedforward it
# corrects, one tick after that feedforward acted, so its fastest (Nyquist) mode grows by
# about 1 + beta*dt / (2*lambda_min(M)) per cycle; lambda_min(M) = 0.0064 kg m^2 (joint 7,
# the flange, whose axis passes through the TCP): ~5 % per cycle at 5 kHz with beta = 3
# (the run diverges after 253 s). The default update (causal) damps that mode instead. At
# 1 kHz the sampled PD itself is unstable with these gains (the flange and the nearly
# aligned joints 1 and 3 have effective inertias of only 0.006-0.04 kg m^2).
sim: {duration: 20.0, control_rate: 5000, substeps: 1}

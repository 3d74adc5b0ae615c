# Study of issue 16, case (f) torque limit at 2x the steady peak |tau| of the exact run (repetitive:
# max over t >= 15 s = [3.614, 7.602] N m, default causal learning update).
# The paper_2link experiment otherwise; scripts/study_perturbations.py runs it for the
# repetitive controller and (--set controller.type=pd) the PD.
name: study_f_torque_2x
robot:
  urdf: ../../robots/uemura_2link.urdf        # [paper] m, l, lg, I of Section V-A
  tip_frame: tip
  # Choice: the vertical plane with gravity along -y (the harder case: the arm must
  # carry its weight). The horizontal-plane run sets gravity to [0, 0, 0].
  gravity: [0.0, -9.81, 0.0]
  damping: [0.0, 0.0]                      # choice: D = 0, the paper gives no viscosity values
surface: {type: plane, point: [-0.2, 0.0, 0.0], normal: [1.0, 0.0, 0.0]}   # [paper] f = x + 0.2
impact: {restitution: 0.5}                 # [paper] reflection coefficient 0.5
reference:
  type: cubic                              # [paper] cubic in t, (10)-(12) satisfied
  period: 1.0                              # choice: Td = 1 s, the scale of the paper's Fig. 3 example
  overrun: 0.3                             # choice: Ts = 0.3 s, covers the cycle-time spread of Fig. 3 (0.8-1.1 s)
  # Choice: impact 0.3 m below the shoulder on the wall; the tip then swings out
  # 0.13 m from the wall in each cycle (a real hammering stroke, Fig. 6).
  impact_point: [-0.2, -0.3, 0.0]
  # Choice: 0.7 m/s normal speed into the wall just before impact (>= 0.5 m/s).
  impact_velocity: [-0.7, 0.0, 0.0]
  # Choice: the elbow branch (q2 < 0) that keeps the elbow 0.25 m on the free side of the wall.
  q_seed: [-1.4, -1.9]
  phi_hat: exact                           # [paper] Phi_hat = Phi(q_r(Td))
controller:
  type: repetitive
  kv: [5.0, 2.0]                           # [paper] N·m·s/rad
  kp: [25.0, 4.0]                          # [paper] N·m/rad
  alpha: 5.0                               # [paper]
  beta: 1.0                                # [paper]
initial:
  # [paper] dq(0) = (0.2 pi, 0.2 pi) rad, ddq(0) = (pi, 2 pi) rad/s. The tip then starts
  # 0.34 m on the free side of the wall.
  dq: [0.6283185307179586, 0.6283185307179586]
  ddq: [3.141592653589793, 6.283185307179586]
sim: {duration: 20.0, control_rate: 1000, substeps: 1}   # choice: 1 kHz digital control, RK4
plant:                                     # the simulated plant only
  torque_limit: [7.228, 15.205]   # N m

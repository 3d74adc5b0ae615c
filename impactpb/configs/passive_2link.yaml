# Passive run of the paper's 2-link arm (Uemura & Kawamura, Section V): no controller
# (tau = 0), no reference, an absolute initial state. A physics check: the undamped double
# pendulum swings (chaotically) under gravity in its vertical plane and bounces on the wall
# x = -0.2 m; energy is conserved between impacts and lost at each one (restitution 0.8,
# eq. (7): KE+ < KE-), which metrics.json reports as max_energy_gain_at_impact < 0.
name: passive_2link
robot:
  urdf: ../robots/uemura_2link.urdf   # relative to this file
  tip_frame: tip
  gravity: [0.0, -9.81, 0.0]          # [m/s^2], in the plane of motion
  damping: [0.0, 0.0]                 # [N·m·s/rad]
surface: {type: plane, point: [-0.2, 0.0, 0.0], normal: [1.0, 0.0, 0.0]}   # x + 0.2 = 0
impact: {restitution: 0.8}
controller: {type: none}
initial:
  q: [-1.0, -1.0]     # [rad]: tip at (0.058, -0.48) m, 0.26 m from the wall
  v: [-2.0, 0.0]      # [rad/s]: swinging towards the wall
sim: {duration: 5.0, control_rate: 1000, substeps: 1}

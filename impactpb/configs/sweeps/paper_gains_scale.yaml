# Where does the paper's repetitive controller (32)-(33) converge? The 2-link arm of
# Section V (configs/paper_2link.yaml) over its learning gain beta and alpha of (33), and
# a common factor on both initial errors dq(0), ddq(0) (1 = the paper's (0.2 pi, 0.2 pi) rad,
# (pi, 2 pi) rad/s). 10 s runs: the paper's run has converged after 8 s.
#   impactpb sweep configs/sweeps/paper_gains_scale.yaml --out runs/sweeps/gains --report
# A point converged when max |dq| over its last second is <= tolerance (and no cycle
# violates (19)). Factors above ~1.3 put the initial tip inside the wall for some points:
# those points are recorded as bad_input, not dropped.
sweep:
  base: ../paper_2link.yaml
  set: [sim.duration=10]
  axes:
    - {key: controller.beta, grid: "logspace(-1, 1, 5)"}       # 0.1 ... 10 N*m*s/rad
    - {key: controller.alpha, grid: [1.0, 2.5, 5.0, 10.0]}     # 1/s
    - {scale: [initial.dq, initial.ddq], grid: [0.25, 0.5, 1.0, 1.25], name: initial_scale}
  tolerance: 0.05                                             # rad

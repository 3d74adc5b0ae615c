# The paper's arm under the repetitive controller (32)-(33) over the restitution
# coefficient e of the wall and the reference period Td (the cubic reference is redesigned
# for each Td, with Phi_hat = Phi(q_r(Td)) for each e). 10 s runs from the paper's
# initial errors.
#   impactpb sweep configs/sweeps/restitution_period.yaml --out runs/sweeps/e_td --report
sweep:
  base: ../paper_2link.yaml
  set: [sim.duration=10]
  axes:
    - {key: impact.restitution, grid: "linspace(0.1, 0.9, 9)"}
    - {key: reference.period, grid: [0.6, 0.8, 1.0, 1.2, 1.5]}   # s
  tolerance: 0.05                                                # rad

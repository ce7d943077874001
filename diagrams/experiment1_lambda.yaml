# Panda Experiment 1 with the QP paper's lambda form of the impact-aware
# constraints (eqs. 29-30 for one impulse K lambda of the polyhedron, eq. 33)
# instead of the robust vertex form. OSQP needs thousands of iterations on this
# form, so it runs on Clarabel (interior point).
base: experiment1.yaml
controller: !ImpactAwareQpConfig
  robust: false
  solver: clarabel

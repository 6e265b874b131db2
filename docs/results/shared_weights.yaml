# The weights every variant ran with before the tuning study, as a `--weights` overlay:
# proposed and convex share the set chosen while building the proposed model (table1's
# defaults), mit runs with MIT Cheetah-Software's own proportions (ConvexMPCLocomotion.cpp's
# Q x 100). `qmpc run S --controller all --weights docs/results/shared_weights.yaml` gives
# back the rows of docs/results.md's shared-weights table.
mpc:
  variants:
    proposed:
      w_p: [40.0, 40.0, 100.0]
      w_pdot: [2.0, 2.0, 2.0]
      w_theta: [200.0, 200.0, 100.0]
      w_omega: [0.5, 0.5, 0.5]
    convex:
      w_p: [40.0, 40.0, 100.0]
      w_pdot: [2.0, 2.0, 2.0]
      w_theta: [200.0, 200.0, 100.0]
      w_omega: [0.5, 0.5, 0.5]
    mit:
      w_theta: [25.0, 25.0, 1000.0]
      w_p: [200.0, 200.0, 5000.0]
      w_omega: [0.0, 0.0, 30.0]
      w_pdot: [20.0, 20.0, 10.0]

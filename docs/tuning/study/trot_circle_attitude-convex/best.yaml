# qmpc tune trot_circle_attitude --controller convex: best of 3 trials (trial 2), objective 0.2698
# (mean over 2 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    convex:
      w_p: [156.7667719550607, 156.7667719550607, 3766.5768415992948]
      w_pdot: [10.323260351976563, 10.323260351976563, 5.301709347576826]
      w_theta: [49.501595537331944, 49.501595537331944, 383.33321561566635]
      w_omega: [0.15414734761917095, 0.15414734761917095, 28.765041432546976]

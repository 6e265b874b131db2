# qmpc tune trot_circle_attitude --controller convex: best of 20 trials (trial 19), objective 0.1409
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    convex:
      w_p: [5887.8742844223325, 5887.8742844223325, 27913.655093258432]
      w_pdot: [148.91261203481312, 148.91261203481312, 23.555145219777238]
      w_theta: [1501.6963791182955, 1501.6963791182955, 3.820242162571162]
      w_omega: [0.006148031801967508, 0.006148031801967508, 0.0517961362429841]

# qmpc tune trot_circle_attitude --controller proposed: best of 3 trials (trial 0), objective 0.1230
# (mean over 2 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    proposed:
      w_p: [40.0, 40.0, 100.0]
      w_pdot: [2.0, 2.0, 2.0]
      w_theta: [200.0, 200.0, 100.0]
      w_omega: [0.5, 0.5, 0.5]

# qmpc tune trot_circle_attitude --controller mit: best of 3 trials (trial 1), objective 0.2911
# (mean over 2 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    mit:
      w_p: [200.0, 200.0, 5000.0]
      w_pdot: [20.0, 20.0, 10.0]
      w_theta: [25.0, 25.0, 1000.0]
      w_omega: [0.001, 0.001, 30.0]

# qmpc tune trot_circle_attitude --controller mit: best of 20 trials (trial 17), objective 0.1748
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    mit:
      w_p: [1.1349112761128246, 1.1349112761128246, 1549.2192883214386]
      w_pdot: [194.02408613822823, 194.02408613822823, 3.2350671529204016]
      w_theta: [2989.446796039462, 2989.446796039462, 999.3692794751819]
      w_omega: [0.07231934776328261, 0.07231934776328261, 23.560583768790607]

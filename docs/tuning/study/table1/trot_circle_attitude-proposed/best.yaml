# qmpc tune trot_circle_attitude --controller proposed: best of 20 trials (trial 14), objective 0.0727
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    proposed:
      w_p: [1423.0904073206611, 1423.0904073206611, 10.520350045644618]
      w_pdot: [0.0876865757563074, 0.0876865757563074, 1.323452621014146]
      w_theta: [3375.4267236211026, 3375.4267236211026, 3.2770841485122384]
      w_omega: [0.10175249822950543, 0.10175249822950543, 0.026344427719201133]

# qmpc tune trot_circle_attitude --controller proposed: best of 20 trials (trial 11), objective 0.0801
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    proposed:
      w_p: [12.378752785978351, 12.378752785978351, 153.4221621557644]
      w_pdot: [6.076905498310609, 6.076905498310609, 4.586649426664579]
      w_theta: [8167.769200160374, 8167.769200160374, 7.562571462530086]
      w_omega: [0.008161212508778964, 0.008161212508778964, 0.001855373100573404]

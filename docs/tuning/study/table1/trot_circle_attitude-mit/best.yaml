# qmpc tune trot_circle_attitude --controller mit: best of 20 trials (trial 13), objective 0.1714
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    mit:
      w_p: [6.31757380283248, 6.31757380283248, 6431.235385525877]
      w_pdot: [865.555797986208, 865.555797986208, 230.57979924979333]
      w_theta: [7071.702134765005, 7071.702134765005, 2895.623356744331]
      w_omega: [0.5448823686282688, 0.5448823686282688, 0.15739968616220312]

# qmpc tune /work/wt-tune/docs/tuning/stand_attitude_short.yaml --controller mit: best of 20 trials (trial 17), objective 0.2621
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    mit:
      w_p: [3.342156236607165, 3.342156236607165, 41193.06083724772]
      w_pdot: [16.58798066920621, 16.58798066920621, 0.023748938073453386]
      w_theta: [2205.046126933022, 2205.046126933022, 1355.3526370859004]
      w_omega: [0.00608557532526137, 0.00608557532526137, 0.014575099210189643]

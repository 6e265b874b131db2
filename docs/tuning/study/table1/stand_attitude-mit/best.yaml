# qmpc tune /work/wt-tune/docs/tuning/stand_attitude_short.yaml --controller mit: best of 20 trials (trial 19), objective 0.2468
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    mit:
      w_p: [26.603117879404092, 26.603117879404092, 66.95550971200592]
      w_pdot: [496.9784627134975, 496.9784627134975, 0.2524171352783759]
      w_theta: [2497.7551787059338, 2497.7551787059338, 4156.993557391746]
      w_omega: [0.002273972560831272, 0.002273972560831272, 0.06345794430058933]

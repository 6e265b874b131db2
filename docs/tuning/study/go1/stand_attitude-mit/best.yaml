# qmpc tune /work/wt-tune/docs/tuning/stand_attitude_short.yaml --controller mit: best of 20 trials (trial 18), objective 0.1366
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    mit:
      w_p: [3723.626994121046, 3723.626994121046, 1323.2653943992616]
      w_pdot: [96.71851383259305, 96.71851383259305, 2.1829647664483196]
      w_theta: [1117.2587296466206, 1117.2587296466206, 9850.344073670707]
      w_omega: [0.001246951482665138, 0.001246951482665138, 0.001039033316402182]

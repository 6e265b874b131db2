# qmpc tune /work/wt-tune/docs/tuning/stand_attitude_short.yaml --controller proposed: best of 20 trials (trial 6), objective 0.1555
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    proposed:
      w_p: [27.417736752420954, 27.417736752420954, 153.16508243748706]
      w_pdot: [30.772018129755704, 30.772018129755704, 0.020004484210638857]
      w_theta: [464.5867951512478, 464.5867951512478, 481.4503186400561]
      w_omega: [0.011269711680133679, 0.011269711680133679, 0.00441195920676439]

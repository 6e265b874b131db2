# qmpc tune /work/wt-tune/docs/tuning/stand_attitude_short.yaml --controller proposed: best of 20 trials (trial 19), objective 0.1325
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    proposed:
      w_p: [54.40738878010552, 54.40738878010552, 1424.9464326075772]
      w_pdot: [304.6043205381917, 304.6043205381917, 0.2880910058862525]
      w_theta: [3606.224400899653, 3606.224400899653, 1508.648382373446]
      w_omega: [0.0028696912184463744, 0.0028696912184463744, 0.13024771122617373]

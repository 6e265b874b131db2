# qmpc tune /work/wt-tune/docs/tuning/stand_attitude_short.yaml --controller proposed: best of 20 trials (trial 19), objective 0.0981
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    proposed:
      w_p: [17.5389574413947, 17.5389574413947, 3552.543116195549]
      w_pdot: [270.6113579415924, 270.6113579415924, 15.24305284928451]
      w_theta: [6406.1410810134375, 6406.1410810134375, 2731.9145399521954]
      w_omega: [0.009035334690586632, 0.009035334690586632, 0.014300646285794043]

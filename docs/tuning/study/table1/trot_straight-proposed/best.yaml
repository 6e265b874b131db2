# qmpc tune trot_straight --controller proposed: best of 20 trials (trial 17), objective 0.1112
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    proposed:
      w_p: [2691.432751489567, 2691.432751489567, 77755.75169975575]
      w_pdot: [56.53151114428543, 56.53151114428543, 4.74162130135903]
      w_theta: [52.84089267058086, 52.84089267058086, 5729.856924462859]
      w_omega: [0.19700087601283348, 0.19700087601283348, 3.7939989804211818]

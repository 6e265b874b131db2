# qmpc tune trot_circle_attitude --controller convex: best of 20 trials (trial 19), objective 0.1688
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    convex:
      w_p: [9.008665354355884, 9.008665354355884, 10172.590853641195]
      w_pdot: [352.9540111145245, 352.9540111145245, 60.643143605790875]
      w_theta: [6460.443629665035, 6460.443629665035, 2037.1422733248467]
      w_omega: [0.021156349259200905, 0.021156349259200905, 3.664552783957691]

# qmpc tune trot_straight --controller mit: best of 20 trials (trial 2), objective 0.0878
# (mean over 3 seeded perturbations of the figure of merit / the paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights THIS_FILE
mpc:
  variants:
    mit:
      w_p: [7155.682161754869, 7155.682161754869, 82.64328927007725]
      w_pdot: [90.91283280651459, 90.91283280651459, 4.410365667970983]
      w_theta: [187.14500686240672, 187.14500686240672, 5039.489598671214]
      w_omega: [0.002265584636656667, 0.002265584636656667, 0.0027267573880087295]

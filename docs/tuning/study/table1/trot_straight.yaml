# table1 on trot_straight: each variant's tuned set, at the common budget of 20 trials (qmpc tune-all). Use: qmpc run trot_straight --robot table1 --controller all --weights THIS_FILE
mpc:
  variants:
    convex:
      w_omega: [0.00226558, 0.00226558, 0.00272676]
      w_p: [7155.68, 7155.68, 82.6433]
      w_pdot: [90.9128, 90.9128, 4.41037]
      w_theta: [187.145, 187.145, 5039.49]
    mit:
      w_omega: [0.00226558, 0.00226558, 0.00272676]
      w_p: [7155.68, 7155.68, 82.6433]
      w_pdot: [90.9128, 90.9128, 4.41037]
      w_theta: [187.145, 187.145, 5039.49]
    proposed:
      w_omega: [0.00226558, 0.00226558, 0.00272676]
      w_p: [7155.68, 7155.68, 82.6433]
      w_pdot: [90.9128, 90.9128, 4.41037]
      w_theta: [187.145, 187.145, 5039.49]

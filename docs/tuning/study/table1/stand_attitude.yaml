# table1 on stand_attitude: each variant's tuned set, at the common budget of 20 trials (qmpc tune-all). Use: qmpc run stand_attitude --robot table1 --controller all --weights THIS_FILE
mpc:
  variants:
    convex:
      w_omega: [0.00286969, 0.00286969, 0.130248]
      w_p: [54.4074, 54.4074, 1424.95]
      w_pdot: [304.604, 304.604, 0.288091]
      w_theta: [3606.22, 3606.22, 1508.65]
    mit:
      w_omega: [0.00227397, 0.00227397, 0.0634579]
      w_p: [26.6031, 26.6031, 66.9555]
      w_pdot: [496.978, 496.978, 0.252417]
      w_theta: [2497.76, 2497.76, 4156.99]
    proposed:
      w_omega: [0.00286969, 0.00286969, 0.130248]
      w_p: [54.4074, 54.4074, 1424.95]
      w_pdot: [304.604, 304.604, 0.288091]
      w_theta: [3606.22, 3606.22, 1508.65]

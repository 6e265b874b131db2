# table1 on stand_attitude: each variant's tuned set, at the common budget of 20 trials (qmpc tune-all). Use: qmpc run stand_attitude --robot table1 --controller all --weights THIS_FILE
mpc:
  variants:
    convex:
      w_omega: [0.00608558, 0.00608558, 0.0265945]
      w_p: [3.25767, 3.25767, 41193.1]
      w_pdot: [16.588, 16.588, 0.0237489]
      w_theta: [2205.05, 2205.05, 1368.07]
    mit:
      w_omega: [0.00608558, 0.00608558, 0.0145751]
      w_p: [3.34216, 3.34216, 41193.1]
      w_pdot: [16.588, 16.588, 0.0237489]
      w_theta: [2205.05, 2205.05, 1355.35]
    proposed:
      w_omega: [0.0112697, 0.0112697, 0.00441196]
      w_p: [27.4177, 27.4177, 153.165]
      w_pdot: [30.772, 30.772, 0.0200045]
      w_theta: [464.587, 464.587, 481.45]

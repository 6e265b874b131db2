# table1 on trot_circle_attitude: each variant's tuned set, at the common budget of 20 trials (qmpc tune-all). Use: qmpc run trot_circle_attitude --robot table1 --controller all --weights THIS_FILE
mpc:
  variants:
    convex:
      w_omega: [0.00614803, 0.00614803, 0.0517961]
      w_p: [5887.87, 5887.87, 27913.7]
      w_pdot: [148.913, 148.913, 23.5551]
      w_theta: [1501.7, 1501.7, 3.82024]
    mit:
      w_omega: [0.544882, 0.544882, 0.1574]
      w_p: [6.31757, 6.31757, 6431.24]
      w_pdot: [865.556, 865.556, 230.58]
      w_theta: [7071.7, 7071.7, 2895.62]
    proposed:
      w_omega: [0.101752, 0.101752, 0.0263444]
      w_p: [1423.09, 1423.09, 10.5204]
      w_pdot: [0.0876866, 0.0876866, 1.32345]
      w_theta: [3375.43, 3375.43, 3.27708]

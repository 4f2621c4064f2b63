# sidestep tune: trial 15, the best of 14 trials; score_k4 0.2197 on the training worlds
# sidestep tune vfh_plus barn --data /work/shared/data/barn/barn_train.npz --worlds 1,5,10,15,20,25,29,34,39,44,49,53,58,63,68,73,77,82,87,92,97,101,106,111,116,121,125,130,135,140,145,149,154,159,164,169,173,178,183,188,193,197,202,207,212,217,221,226,231,236,241,245,250,255,260,265,269,274,279,284,289,293,298 --holdout 0.5 --trials 14 --jobs 1 --out results/tune_vfh_plus
# use: sidestep bench SUITE -c vfh_plus --params best.yaml  (or sidestep run SCENARIO -c vfh_plus --params best.yaml)
vfh_plus:
  window_radius: 0.8128017265876492
  max_speed: 1.407562762396071
  k_omega: 4.20612288528134
  safety: 0.046721523594528046
  tau_low: 153.70815489382912
  tau_high: 604.734155722814
  mu1: 2.8361966183044904
  mu2: 4.399701911193257
  mu3: 1.7453780612983796

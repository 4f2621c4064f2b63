# sidestep tune: trial 8, the best of 10 finished trials; score_k4 0.2466 on the training worlds
# sidestep tune global_dwa barn --data ../shared/data/barn/barn_train.npz --worlds 1,5,10,15,20,25,29,34,39,44,49,53,58,63,68,73,77,82,87,92,97,101,106,111,116,121,125,130,135,140,145,149,154,159,164,169,173,178,183,188,193,197,202,207,212,217,221,226,231,236,241,245,250,255,260,265,269,274,279,284,289,293,298 --holdout 0.5 --trials 10 --jobs 1 --out results/tune_global_dwa
# use: sidestep bench SUITE -c global_dwa --params best.yaml  (or sidestep run SCENARIO -c global_dwa --params best.yaml)
global_dwa:
  horizon: 0.8694038876102632
  headway: 0.7826775018523735
  safety_margin: 0.03722364871003602
  dist_cap: 0.5119918023308554
  alpha: 0.5500047323184393
  beta: 0.3136903516666323
  gamma: 4.746194325036583
  inflate: 0.05065698246510306

# sidestep tune: trial 0, the best of 12 trials; score_k4 0.2099 on the training worlds
# sidestep tune dwa barn --data /work/shared/data/barn/barn_train.npz --worlds 1,5,10,15,20,25,29,34,39,44,49,53,58,63,68,73,77,82,87,92,97,101,106,111,116,121,125,130,135,140,145,149,154,159,164,169,173,178,183,188,193,197,202,207,212,217,221,226,231,236,241,245,250,255,260,265,269,274,279,284,289,293,298 --holdout 0.5 --trials 12 --space docs/tune/dwa_weights_space.yaml --jobs 2 --out results/tune_dwa_weights
# use: sidestep bench SUITE -c dwa --params best.yaml  (or sidestep run SCENARIO -c dwa --params best.yaml)
dwa:
  alpha: 0.5
  beta: 1.0
  gamma: 0.5
  headway: 0.5

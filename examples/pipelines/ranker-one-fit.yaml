# The default pipeline with the ranker reading the primitives stage's fits alone: no second fit of
# the parts whose fit reaches past their points, and no mean score over the two fits (an ablation;
# the default ranks by that mean).
version: 1
seed: 0
stages:
  selector:
    plugin: ranker
    params: {second_fits: false}

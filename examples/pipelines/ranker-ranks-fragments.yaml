# The default pipeline with the ranker ranking every competing part, pieces of a larger part's
# surface too (an ablation; the default passes those over).
version: 1
seed: 0
stages:
  selector:
    plugin: ranker
    params: {pass_over_fragments: false}

# The default pipeline with the ranker scoring the parts under the primitives stage's draw of their
# fits alone (and its second fits), not under three draws: about a third of the selector's time.
version: 1
seed: 0
stages:
  selector:
    plugin: ranker
    params: {fit_draws: 1}

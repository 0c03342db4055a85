# The default pipeline with fits kept within each part's points: a sheet (a knife blade, a spatula's
# head) is otherwise often fitted as one face of a far larger model. For whole surfaces, not partial
# views, whose hidden side it shrinks (an ablation; the shipped selectors were trained on the
# default's fits and choose worse on these).
version: 1
seed: 0
stages:
  primitives:
    plugin: superquadric
    params: {overreach_weight: 0.3}

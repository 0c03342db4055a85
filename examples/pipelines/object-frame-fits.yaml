# The default pipeline with every part fitted along the object's own principal axes instead of the
# file's: the same object, turned, gets the same fits (an ablation; the shipped selectors were
# trained on fits along the file's axes and choose worse on these).
version: 1
seed: 0
stages:
  primitives:
    plugin: superquadric
    params: {fit_frame: object}

# The default pipeline without the segmenter's fit check: parts are cut at concavities only, even
# where one superellipsoid fits the pieces on both sides of a cut (an ablation of the default).
version: 1
seed: 0
stages:
  segmenter:
    plugin: curvature
    params: {fit_merge: 0}

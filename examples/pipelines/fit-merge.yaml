# The default pipeline with the segmenter's fit check: adjacent parts that one superellipsoid fits
# within 3 % of the object's radius (and 1.5 × the parts' own fit) are merged.
version: 1
seed: 0
stages:
  segmenter:
    plugin: curvature
    params: {fit_merge: 0.03, fit_merge_ratio: 1.5}

# The default pipeline without the segmenter's second try, after smoothing, on a mesh that comes
# out as one part (an ablation of the default).
version: 1
seed: 0
stages:
  segmenter:
    plugin: curvature
    params: {smoothed_retry: 0}

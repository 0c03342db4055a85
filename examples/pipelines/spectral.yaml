# Spectral clustering instead of the curvature segmenter (an ablation of the segmentation family).
version: 1
stages:
  segmenter:
    plugin: spectral
    params: {max_parts: 5}

# The segmentation benchmark: each segmenter scored against the human segmentations.
version: 1
pipeline: {stages: {closure: {plugin: prop1, params: {max_seconds: 0.5}}}}
axes:
  segmenter:
    stage: segmenter
    variants:
      curvature: {plugin: curvature}
      spectral: {plugin: spectral}
      whole: {plugin: whole}
dataset: {kind: psb, path: ../../shared/data/psb}
seeds: [0]
timeout: 300

# A small ablation: two segmenters × the meshes in build/demo (made by `make demo`) × two seeds.
version: 1
pipeline: {stages: {closure: {plugin: prop1, params: {max_seconds: 2}}}}
axes:
  segmenter:
    stage: segmenter
    variants:
      curvature: {plugin: curvature}
      components: {plugin: components}
dataset: {kind: meshes, path: ../build/demo}
seeds: [0, 1]
timeout: 120

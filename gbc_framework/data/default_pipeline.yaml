# GBC default pipeline: used for every stage a pipeline file leaves out.
version: 1
seed: 0
stages:
  segmenter:
    plugin: curvature
  primitives:
    plugin: superquadric
  selector:
    plugin: ranker
  closure:
    plugin: prop1
    params:
      fingers: 4
      mu: 0.5
      cone_edges: 8
  hand:
    plugin: none
  approach:
    plugin: none
  check:
    plugin: none

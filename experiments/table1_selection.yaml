# The paper's Table I: which part is chosen on real labelled objects, MLP and ranker vs the baselines.
version: 1
pipeline: {stages: {closure: {plugin: prop1, params: {max_seconds: 1}}}}
axes:
  selector:
    stage: selector
    variants:
      mlp: {plugin: mlp}
      ranker: {plugin: ranker}
      largest: {plugin: largest}
      most-elongated: {plugin: most-elongated}
      random: {plugin: random}
dataset: {kind: labels, path: ../../shared/data/objects/labels.json}
seeds: [0]
timeout: 300

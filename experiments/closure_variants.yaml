# Closure variants on the real objects: Prop-1 (extended, paper) vs exact-test sampling, 4 and 5 fingers.
version: 1
axes:
  closure:
    stage: closure
    variants:
      prop1-extended-4: {plugin: prop1, params: {fingers: 4, max_seconds: 2}}
      prop1-paper-4: {plugin: prop1, params: {fingers: 4, variant: paper, max_seconds: 2}}
      sampling-4: {plugin: sampling, params: {fingers: 4, max_seconds: 2}}
      prop1-extended-5: {plugin: prop1, params: {fingers: 5, max_seconds: 2}}
dataset: {kind: labels, path: ../../shared/data/objects/labels.json}
seeds: [0, 1]
timeout: 300

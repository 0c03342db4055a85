# The paper's Table II: time against object size. Make the meshes first (629, 7,360 and 183,534
# vertices, subdivided generated objects):  .venv/bin/python experiments/make_sized_meshes.py build/sized
version: 1
axes:
  closure:
    stage: closure
    variants:
      prop1: {plugin: prop1, params: {max_seconds: 5}}
      sampling: {plugin: sampling, params: {max_seconds: 5}}
dataset: {kind: meshes, path: ../build/sized}
seeds: [0, 1, 2]
timeout: 600

# The ablation baselines with explicit parameters: connected components, largest part, random
# contact sets checked by the exact test.
version: 1
seed: 0
stages:
  segmenter:
    plugin: components
    params: {min_area_fraction: 0.01}
  selector:
    plugin: largest
  closure:
    plugin: sampling
    params: {fingers: 4, mu: 0.5, cone_edges: 8, max_seconds: 5}

# The default pipeline with every part of fewer than 1,000 points fitted as it is, never smoothed:
# on a CAD model's sparse points the noise estimate takes curvature and edges for noise (an
# ablation; the shipped ranker was trained on the default's fits and chooses worse on these).
version: 1
seed: 0
stages:
  primitives:
    plugin: superquadric
    params: {denoise_min_points: 1000}

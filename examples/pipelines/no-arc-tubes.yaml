# The default pipeline without the arc-tube fit: C-shaped handles come out as the rigid, tapered or
# bent fits choose them, often a disc or a plate (an ablation; the shipped selectors were trained
# on the default's fits).
version: 1
seed: 0
stages:
  primitives:
    plugin: superquadric
    params: {arc_tubes: false}

"""Grasp meshes from Python: build the pipeline once, then reuse it for every object.

.venv/bin/python examples/grasp_from_python.py build/demo/mug.ply [MORE.ply ...]
"""

import sys

import gbc_framework

pipeline = gbc_framework.load_pipeline(seed=0)  # the default pipeline; add hand="dlr" for a hand
for path in sys.argv[1:]:
    found = gbc_framework.grasp(path, pipeline)
    best = found.grasp
    if found.success and best is not None:
        print(f"{path}: part {found.result.selected_part.label}, {best.fingers} contacts, eps {best.epsilon:.4f}")
        for point, normal in zip(best.points, best.normals):
            print(f"  contact at {point.round(4).tolist()} m, outward normal {normal.round(3).tolist()}")
    else:
        print(f"{path}: no force-closure grasp ({found.result.closure.reason})")

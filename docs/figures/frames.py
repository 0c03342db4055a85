"""Draw docs/figures/frames.png: the object frame, the hand's base-link frame at the grasp and the
approach direction, on a DLR grasp of the example mug.

    .venv/bin/python docs/figures/frames.py build/dlr-mug/grasp.json
"""

import json
import sys
from pathlib import Path

import numpy as np

from gbc_framework.render import render_png
from gbc_framework.scene import SceneLines, load_scene

AXIS_COLOURS = ((220, 30, 30), (30, 160, 30), (30, 60, 220))  # x red, y green, z blue


def axes(pose: np.ndarray, length: float, name: str) -> list[SceneLines]:
    origin = pose[:3, 3]
    return [
        SceneLines(f"{name} {'xyz'[i]}", np.array([[origin, origin + length * pose[:3, i]]]), c)
        for i, c in enumerate(AXIS_COLOURS)
    ]


def main(grasp_json: str) -> None:
    doc = json.loads(Path(grasp_json).read_text())
    scene = load_scene(grasp_json)
    wrist = np.array(doc["hand"]["wrist_pose"])
    size = doc["object"]["diagonal"] * 0.8
    approach = wrist[:3, :3] @ np.array(doc["hand"]["approach_direction"])
    start = wrist[:3, 3] - 1.5 * size * approach
    scene.layers["path"] = [
        *axes(np.eye(4), size, "object frame"),
        *axes(wrist, size * 0.6, "hand base link"),
        SceneLines("approach direction", np.array([[start, wrist[:3, 3]]]), (0, 0, 0)),
    ]
    scene.title = "object frame (at the file's origin) and the hand's base link at the grasp; black: approach"
    render_png(scene, Path(__file__).with_name("frames.png"), size=(1200, 900))


if __name__ == "__main__":
    main(sys.argv[1])

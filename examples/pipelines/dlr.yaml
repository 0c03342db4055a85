# Full pipeline with a real hand: the DLR hand placed by RLG, its approach planned by OMPL.
version: 1
seed: 0
stages:
  closure:
    plugin: prop1
    params: {fingers: 4, mu: 0.5, max_seconds: 0.5}
  hand:
    plugin: rlg
    params: {hand: dlr, mu: 0.5, max_poses: 80}
  approach:
    plugin: ompl
    params: {planner: RRTConnect, backoff: 0.12, max_seconds: 1.0}

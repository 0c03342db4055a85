"""The hand library: hand descriptions, URDF models, hands from DH tables, collision checks, IK,
reachable workspaces, and loading a hand by name or file (built once per process)."""

"""Hand grasps of a ``grasp.json`` written for other tools: MoveIt's ``moveit_msgs/Grasp`` (YAML) and
GraspIt!'s world files (XML)."""

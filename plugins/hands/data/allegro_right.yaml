# The Allegro right hand from the `example-robot-data` package (install: pip install -e '.[allegro]').
# Fingertips are the URDF's 12 mm collision spheres; the fingers curl toward +x of palm_link.
name: allegro
description: "Allegro right hand (example-robot-data): 4 fingers, 16 DOF"
urdf: package://example-robot-data/robots/allegro_hand_description/urdf/allegro_right_hand.urdf
mesh_dir: package://example-robot-data/robots/allegro_hand_description
palm_link: palm_link
approach_direction: [1, 0, 0]
approach_point: [0.05, 0.0, 0.08]
# Allegro Hand V4: 0.7 N·m per joint, about 7 N at a fingertip 10 cm out (the URDF's effort="15" is a placeholder)
fingertip_force: 7.0
fingers:
  - {name: index, tip_link: link_3.0_tip, pad_point: [0.012, 0, 0], pad_normal: [1, 0, 0], pad_radius: 0.012, pad_angle: 75}
  - {name: middle, tip_link: link_7.0_tip, pad_point: [0.012, 0, 0], pad_normal: [1, 0, 0], pad_radius: 0.012, pad_angle: 75}
  - {name: ring, tip_link: link_11.0_tip, pad_point: [0.012, 0, 0], pad_normal: [1, 0, 0], pad_radius: 0.012, pad_angle: 75}
  - {name: thumb, tip_link: link_15.0_tip, pad_point: [0.012, 0, 0], pad_normal: [1, 0, 0], pad_radius: 0.012, pad_angle: 75}

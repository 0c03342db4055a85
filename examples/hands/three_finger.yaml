# A small user hand: three 2-link fingers (distal joints coupled by <mimic>, driven by GBC),
# box/cylinder/sphere collision shapes. Use it with: gbc grasp MESH --hand examples/hands/three_finger.yaml --fingers 3
name: three_finger
urdf: three_finger.urdf
palm_link: palm
approach_direction: [0, 0, 1]
approach_point: [0, 0, 0.08]
fingers:
  - {name: a, tip_link: a_tip, pad_point: [0.009, 0, 0], pad_normal: [1, 0, 0], pad_radius: 0.009}
  - {name: b, tip_link: b_tip, pad_point: [0.009, 0, 0], pad_normal: [1, 0, 0], pad_radius: 0.009}
  - {name: c, tip_link: c_tip, pad_point: [-0.009, 0, 0], pad_normal: [-1, 0, 0], pad_radius: 0.009}

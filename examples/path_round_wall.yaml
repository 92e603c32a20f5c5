# One arm carrying the camera, a wall between its home pose and the task:
# `viewplan plan examples/path_round_wall.yaml --require-path` plans a joint path round it.
name: path_round_wall
camera:
  robot: arm
  horizontal_fov: 0.8
  camera_to_flange: {xyz: [0.0, 0.0, 0.05]}
robots:
  - name: arm
    model: puma560
obstacles:
  - {name: floor, pose: {xyz: [0.0, 0.0, -0.025]}, box: {size: [2.4, 2.4, 0.05]}}
  # 0.5 m x 0.6 m wall on the 45-degree ray from the arm's axis, 0.6 m to 1.1 m out.
  - {name: wall, pose: {xyz: [0.601, 0.601, 0.7], rpy: [0.0, 0.0, 0.7854]}, box: {size: [0.5, 0.02, 0.6]}}
task:
  type: inspection
  frame: {xyz: [0.0, 0.75, 0.05]}
  box: [0.1, 0.1, 0.1]

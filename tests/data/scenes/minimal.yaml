# The smallest valid scene: one built-in robot carrying the camera, a box task.
camera:
  robot: arm
  horizontal_fov: 1.0
robots:
  - name: arm
    model: puma560
task:
  box: [0.1, 0.1, 0.05]

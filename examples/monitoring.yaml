# Progress monitoring of a wide area: a conveyor carrying parts past a workstation.
# The camera arm stands on a riser beside the line and must take in the whole
# loading area from a distance, over a safety fence and past a tall cabinet.
name: monitoring
camera:
  robot: overseer
  image_size: [1024, 768]
  horizontal_fov: 1.0
  lens: {focal_length: 0.006, f_number: 8.0, focus_distance: 1.5, circle_of_confusion: 1.2e-5}
  min_resolution: 0.3
  camera_to_flange: {xyz: [0.0, 0.0, 0.06]}
robots:
  - name: overseer
    model: puma560
    base: {xyz: [-1.2, 0.2, 0.5]}
obstacles:
  - {name: floor_slab, pose: {xyz: [0.0, 0.0, -0.05]}, box: {size: [4.0, 3.0, 0.1]}}
  - {name: riser, pose: {xyz: [-1.2, 0.2, 0.25]}, box: {size: [0.4, 0.4, 0.5]}}
  - {name: conveyor, pose: {xyz: [0.2, 0.0, 0.35]}, box: {size: [2.0, 0.5, 0.1]}}
  - {name: conveyor_leg_a, pose: {xyz: [-0.6, 0.0, 0.15]}, box: {size: [0.06, 0.4, 0.3]}}
  - {name: conveyor_leg_b, pose: {xyz: [1.0, 0.0, 0.15]}, box: {size: [0.06, 0.4, 0.3]}}
  - {name: part_1, pose: {xyz: [-0.2, 0.05, 0.45]}, box: {size: [0.15, 0.15, 0.1]}}
  - {name: part_2, pose: {xyz: [0.25, -0.1, 0.45]}, box: {size: [0.15, 0.15, 0.1]}}
  - {name: part_3, pose: {xyz: [0.6, 0.08, 0.45]}, box: {size: [0.15, 0.15, 0.1]}}
  - {name: fence, pose: {xyz: [-0.7, 0.0, 0.6]}, box: {size: [0.03, 1.8, 1.2]}}
  - {name: cabinet, pose: {xyz: [0.2, 0.8, 0.9]}, box: {size: [0.6, 0.4, 1.8]}}
workspace:
  - {normal: [0.0, 0.0, 1.0], offset: 0.6}
task:
  type: monitoring
  frame: {xyz: [0.2, 0.0, 0.5]}
  box: [1.2, 0.5, 0.2]

# The paper's Fig. 1 workcell (Triggs & Laugier 1995, section 6): two Puma-560-like
# arms on a table. The left arm carries the camera; the right arm stands still, its
# gripper lowered over the near (-x) wall of the right-hand box, so its forearm cuts
# the camera arm's views of the peg in two. Two open boxes (four thin walls and a
# bottom each); the task is a clear view of the peg standing in the right-hand box.
# World frame: z up, the table top at z = 0, x from the camera arm toward the other.
name: demo
camera:
  robot: left
  image_size: [640, 480]
  horizontal_fov: 0.7
  lens: {focal_length: 0.008, f_number: 4.0, focus_distance: 0.6, circle_of_confusion: 1.0e-5}
  min_resolution: 1.0
  camera_to_flange: {xyz: [0.0, 0.0, 0.05]}
  body: [0.06, 0.06, 0.08]
robots:
  - name: left
    model: puma560
    base: {xyz: [-0.6, -0.05, 0.0]}
  - name: right
    model: puma560
    base: {xyz: [0.75, -0.6, 0.0]}
    joints: [2.7783, 0.1437, -2.4595, 0.0, -0.8259, -0.3633]
obstacles:
  - {name: table, pose: {xyz: [0.0, 0.0, -0.025]}, box: {size: [2.0, 1.5, 0.05]}}
  - {name: left_box.bottom, pose: {xyz: [-0.100, 0.150, 0.005]}, box: {size: [0.32, 0.32, 0.01]}}
  - {name: left_box.wall_-x, pose: {xyz: [-0.255, 0.150, 0.090]}, box: {size: [0.01, 0.32, 0.16]}}
  - {name: left_box.wall_+x, pose: {xyz: [0.055, 0.150, 0.090]}, box: {size: [0.01, 0.32, 0.16]}}
  - {name: left_box.wall_-y, pose: {xyz: [-0.100, -0.005, 0.090]}, box: {size: [0.30, 0.01, 0.16]}}
  - {name: left_box.wall_+y, pose: {xyz: [-0.100, 0.305, 0.090]}, box: {size: [0.30, 0.01, 0.16]}}
  - {name: right_box.bottom, pose: {xyz: [0.300, -0.200, 0.005]}, box: {size: [0.32, 0.32, 0.01]}}
  - {name: right_box.wall_-x, pose: {xyz: [0.145, -0.200, 0.090]}, box: {size: [0.01, 0.32, 0.16]}}
  - {name: right_box.wall_+x, pose: {xyz: [0.455, -0.200, 0.090]}, box: {size: [0.01, 0.32, 0.16]}}
  - {name: right_box.wall_-y, pose: {xyz: [0.300, -0.355, 0.090]}, box: {size: [0.30, 0.01, 0.16]}}
  - {name: right_box.wall_+y, pose: {xyz: [0.300, -0.045, 0.090]}, box: {size: [0.30, 0.01, 0.16]}}
  - {name: peg, pose: {xyz: [0.3, -0.2, 0.08]}, cylinder: {radius: 0.02, length: 0.14}, occludes: false}
workspace:
  - {normal: [0.0, 0.0, 1.0], offset: 0.05}
task:
  type: inspection
  frame: {xyz: [0.3, -0.2, 0.08]}
  box: [0.05, 0.05, 0.15]
  # Inspect the peg's front (-y) face from 45 degrees up: the preferred views lie at
  # the edge of the camera arm's reach, past the other arm's forearm.
  view: {direction: [0.0, -0.7, 0.7], cone: 0.6, distance: [0.35, 0.8], fill: [0.02, 0.4]}


# Visual servoing of a grasp approach: the right arm's gripper descends on a part
# lying in a shallow tray; the camera on the left arm must keep both the gripper
# tip and the part in view (the task region covers both), looking obliquely as the
# servoing preset prefers, past the gripper arm's own links.
name: servoing
camera:
  robot: viewer
  image_size: [640, 480]
  horizontal_fov: 0.9
  lens: {focal_length: 0.006, f_number: 4.0, focus_distance: 0.7, circle_of_confusion: 1.0e-5}
  min_resolution: 0.8
  camera_to_flange: {xyz: [0.0, 0.0, 0.05]}
robots:
  - name: viewer
    model: puma560
    base: {xyz: [-0.55, 0.3, 0.0]}
  - name: gripper
    model: puma560
    base: {xyz: [0.6, 0.0, 0.0]}
    joints: [-0.2617, 2.9452, -0.0785, 0.0, 0.2749, 1.3091]
obstacles:
  - {name: table, pose: {xyz: [0.0, 0.0, -0.025]}, box: {size: [2.0, 1.2, 0.05]}}
  - {name: tray.bottom, pose: {xyz: [0.0, 0.0, 0.005]}, box: {size: [0.4, 0.3, 0.01]}}
  - {name: tray.wall_-x, pose: {xyz: [-0.195, 0.0, 0.035]}, box: {size: [0.01, 0.3, 0.06]}}
  - {name: tray.wall_+x, pose: {xyz: [0.195, 0.0, 0.035]}, box: {size: [0.01, 0.3, 0.06]}}
  - {name: tray.wall_-y, pose: {xyz: [0.0, -0.145, 0.035]}, box: {size: [0.38, 0.01, 0.06]}}
  - {name: tray.wall_+y, pose: {xyz: [0.0, 0.145, 0.035]}, box: {size: [0.38, 0.01, 0.06]}}
  - {name: part, pose: {xyz: [0.0, 0.0, 0.035]}, box: {size: [0.08, 0.05, 0.05]}, occludes: false}
  - {name: lamp_post, pose: {xyz: [-0.25, -0.35, 0.45]}, cylinder: {radius: 0.03, length: 0.9}}
workspace:
  - {normal: [0.0, 0.0, 1.0], offset: 0.08}
task:
  type: servoing
  frame: {xyz: [0.0, 0.0, 0.0]}
  vertices:
    - [-0.06, -0.05, 0.01]
    - [0.06, -0.05, 0.01]
    - [0.06, 0.05, 0.01]
    - [-0.06, 0.05, 0.01]
    - [-0.05, -0.04, 0.22]
    - [0.05, -0.04, 0.22]
    - [0.05, 0.04, 0.22]
    - [-0.05, 0.04, 0.22]
  view:
    direction: [-0.6, 0.3, 0.74]

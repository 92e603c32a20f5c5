# A small camera network: fixed cameras (no robot) may be bolted anywhere on the
# cell's back wall, its side wall or its ceiling (10 cm off them, on brackets). Three stations must be watched: a
# loading point, a press and an unloading chute, with a robot standing between them.
# `viewplan plan fixed_cameras.yaml --views 2` places two cameras that watch all three.
name: fixed_cameras
camera:
  image_size: [1024, 768]
  horizontal_fov: 1.1
  lens: {focal_length: 0.006, f_number: 8.0, focus_distance: 1.6, circle_of_confusion: 1.2e-5}
  min_resolution: 0.3
  mount:
    rectangles:
      - {origin: [-1.4, 1.1, 0.8], u: [2.8, 0.0, 0.0], v: [0.0, 0.0, 1.2]}   # back wall
      - {origin: [1.3, -1.2, 0.8], u: [0.0, 2.2, 0.0], v: [0.0, 0.0, 1.2]}   # side wall
      - {origin: [-1.4, -1.2, 2.1], u: [2.7, 0.0, 0.0], v: [0.0, 2.2, 0.0]}  # ceiling
robots:
  - name: handler
    model: puma560
    base: {xyz: [0.0, 0.0, 0.0]}
obstacles:
  - {name: floor, pose: {xyz: [0.0, 0.0, -0.05]}, box: {size: [3.0, 2.6, 0.1]}}
  - {name: back_wall, pose: {xyz: [0.0, 1.25, 1.1]}, box: {size: [3.0, 0.05, 2.3]}, occludes: false}
  - {name: side_wall, pose: {xyz: [1.45, 0.0, 1.1]}, box: {size: [0.05, 2.6, 2.3]}, occludes: false}
  - {name: ceiling, pose: {xyz: [0.0, 0.0, 2.25]}, box: {size: [3.0, 2.6, 0.05]}, occludes: false}
  - {name: infeed, pose: {xyz: [-0.9, -0.4, 0.4]}, box: {size: [0.6, 0.4, 0.8]}, occludes: false}
  - {name: press, pose: {xyz: [0.7, 0.6, 0.6]}, box: {size: [0.5, 0.5, 1.2]}, occludes: false}
  - {name: chute, pose: {xyz: [0.8, -0.7, 0.3]}, box: {size: [0.4, 0.3, 0.6]}, occludes: false}
  - {name: guard, pose: {xyz: [-0.3, 0.6, 0.6]}, box: {size: [0.05, 0.8, 1.2]}}
workspace:
  - {normal: [0.0, 0.0, 1.0], offset: 0.5}
tasks:
  - name: loading
    type: monitoring
    frame: {xyz: [-0.9, -0.4, 0.85]}
    box: [0.4, 0.3, 0.1]
  - name: press
    type: monitoring
    frame: {xyz: [0.7, 0.6, 0.9], rpy: [0.0, 0.0, 3.1416]}
    box: [0.3, 0.3, 0.3]
    view: {direction: [1.0, 0.0, 1.0]}
  - name: unloading
    type: monitoring
    frame: {xyz: [0.8, -0.7, 0.65]}
    box: [0.3, 0.2, 0.1]
search:
  max_evals: 100

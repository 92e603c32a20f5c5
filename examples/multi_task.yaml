# Several tasks in one cell: the camera arm must check a peg standing in a box,
# locate a part lying on a tray, and watch a fixture being loaded at the far end of
# the table. One view serves all three only poorly (their preferred directions and
# distances differ); `viewplan plan multi_task.yaml --views 2` plans two views that
# serve them between them, and the result says which view serves which task.
name: multi_task
camera:
  robot: arm
  image_size: [640, 480]
  horizontal_fov: 0.9
  lens: {focal_length: 0.008, f_number: 5.6, focus_distance: 0.7, circle_of_confusion: 1.0e-5}
  min_resolution: 0.6
  camera_to_flange: {xyz: [0.0, 0.0, 0.05]}
robots:
  - name: arm
    model: puma560
    base: {xyz: [-0.5, 0.0, 0.0]}
obstacles:
  - {name: table, pose: {xyz: [0.0, 0.0, -0.025]}, box: {size: [2.0, 1.5, 0.05]}}
  - {name: box.wall_-x, pose: {xyz: [0.05, -0.35, 0.06]}, box: {size: [0.01, 0.2, 0.12]}}
  - {name: box.wall_+x, pose: {xyz: [0.25, -0.35, 0.06]}, box: {size: [0.01, 0.2, 0.12]}}
  - {name: box.wall_-y, pose: {xyz: [0.15, -0.45, 0.06]}, box: {size: [0.19, 0.01, 0.12]}}
  - {name: box.wall_+y, pose: {xyz: [0.15, -0.25, 0.06]}, box: {size: [0.19, 0.01, 0.12]}}
  - {name: peg, pose: {xyz: [0.15, -0.35, 0.06]}, cylinder: {radius: 0.015, length: 0.12}, occludes: false}
  - {name: tray, pose: {xyz: [0.1, 0.35, 0.01]}, box: {size: [0.3, 0.2, 0.02]}, occludes: false}
  - {name: fixture, pose: {xyz: [0.55, 0.0, 0.1]}, box: {size: [0.12, 0.2, 0.2]}, occludes: false}
  - {name: post, pose: {xyz: [0.3, 0.05, 0.3]}, cylinder: {radius: 0.03, length: 0.6}}
workspace:
  - {normal: [0.0, 0.0, 1.0], offset: 0.05}
tasks:
  - name: peg
    type: inspection
    frame: {xyz: [0.15, -0.35, 0.08]}
    box: [0.04, 0.04, 0.1]
    weight: 2.0
    view: {direction: [0.0, -0.5, 0.85], cone: 0.6, distance: [0.3, 0.8], fill: [0.02, 0.4]}
  - name: tray_part
    type: location
    frame: {xyz: [0.1, 0.35, 0.04]}
    box: [0.1, 0.08, 0.04]
    view: {fill: [0.02, 0.4]}
  - name: fixture
    type: monitoring
    frame: {xyz: [0.55, 0.0, 0.1]}
    box: [0.14, 0.22, 0.22]
    view: {direction: [-1.0, 0.0, 1.0], distance: [0.6, 1.5]}
search:
  max_evals: 100

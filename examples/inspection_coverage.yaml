# Inspection coverage: every face of a U-channel must be seen square-on (within 40
# degrees), sharp and at 1 px/mm. Its outer sides, end faces, top and slot face every
# way, and the slot's inner walls hide behind each other (self-occlusion), so no single
# view sees more than about a third of it. `viewplan plan inspection_coverage.yaml
# --views 4` plans four views together; `--coverage 0.8` as few as cover 80 %.
name: inspection_coverage
camera:
  robot: arm
  image_size: [640, 480]
  horizontal_fov: 0.9
  lens: {focal_length: 0.008, f_number: 4.0, focus_distance: 0.5, circle_of_confusion: 1.0e-5}
  min_resolution: 1.0
  camera_to_flange: {xyz: [0.0, 0.0, 0.05]}
robots:
  - name: arm
    model: puma560
    base: {xyz: [-0.45, 0.0, 0.0]}
obstacles:
  - {name: table, pose: {xyz: [0.0, 0.0, -0.025]}, box: {size: [1.6, 1.2, 0.05]}}
  - {name: part, pose: {xyz: [0.1, 0.0, 0.04]}, mesh: {file: meshes/channel.stl}, occludes: false}
workspace:
  - {normal: [0.0, 0.0, 1.0], offset: 0.05}
task:
  name: channel
  type: inspection
  frame: {xyz: [0.1, 0.0, 0.04]}
  mesh: {file: meshes/channel.stl}
  view: {cone: 0.7, distance: [0.3, 0.7]}
search:
  max_evals: 120

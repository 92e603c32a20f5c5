# Inspection of a machined bracket on a fixture plate with a URDF 6-axis arm
# (examples/robots/arm6.urdf) carrying the camera. A clamp tower and a tool rack
# stand beside the part; the bracket (a mesh obstacle) is the part whose top edge
# is inspected.
name: inspection-urdf
camera:
  robot: arm
  image_size: [800, 600]
  intrinsics: {fx: 1000.0, fy: 1000.0, cx: 400.0, cy: 300.0}
  lens: {focal_length: 0.012, f_number: 5.6, focus_distance: 0.5, circle_of_confusion: 1.0e-5}
  min_resolution: 1.5
  camera_to_flange: {xyz: [0.0, 0.0, 0.04]}
  body: [0.05, 0.05, 0.08]
robots:
  - name: arm
    urdf: robots/arm6.urdf
    base: {xyz: [-0.55, 0.0, 0.0]}
obstacles:
  - {name: bench, pose: {xyz: [0.0, 0.0, -0.03]}, box: {size: [1.6, 1.0, 0.06]}}
  - {name: fixture_plate, pose: {xyz: [0.15, 0.0, 0.01]}, box: {size: [0.3, 0.24, 0.02]}}
  - name: bracket
    pose: {xyz: [0.15, 0.0, 0.02], rpy: [0.0, 0.0, 0.4]}
    mesh: {file: meshes/bracket.stl}
    occludes: false
  - {name: clamp_tower, pose: {xyz: [0.15, -0.2, 0.2]}, box: {size: [0.08, 0.08, 0.4]}}
  - {name: tool_rack, pose: {xyz: [0.45, 0.1, 0.3]}, box: {size: [0.06, 0.5, 0.6]}}
workspace:
  - {normal: [0.0, 0.0, 1.0], offset: 0.06}
task:
  type: inspection
  frame: {xyz: [0.15, 0.0, 0.07], rpy: [0.0, 0.0, 0.4]}
  box: [0.17, 0.09, 0.1]

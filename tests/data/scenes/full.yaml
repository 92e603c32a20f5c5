# Uses every section: two robots (built-in and URDF), all obstacle kinds incl. mesh
# files, workspace planes, a vertex task with view overrides, evaluator settings.
name: fixture-workcell
camera:
  robot: left
  image_size: [800, 600]
  intrinsics: {fx: 900.0, fy: 905.0, cx: 400.0, cy: 300.0}
  lens: {focal_length: 0.012, f_number: 5.6, focus_distance: 0.7, circle_of_confusion: 1.2e-5}
  min_resolution: 2.0
  camera_to_flange: {xyz: [0.0, 0.05, 0.04], rpy: [0.0, 0.0, 1.5707963]}
  body: [0.05, 0.05, 0.1]
robots:
  - name: left
    model: puma560
    base: {xyz: [-0.6, 0.0, 0.0]}
    home: [0.0, -0.5, 0.5, 0.0, 0.3, 0.0]
    joint_limits:
      - [-2.8, 2.8]
      - [-3.9, 0.7]
      - [-0.8, 3.9]
      - [-1.9, 2.9]
      - [-1.7, 1.7]
      - [-4.6, 4.6]
  - name: right
    urdf: robots/two_link.urdf
    base:
      matrix:
        - [0.0, -1.0, 0.0, 0.6]
        - [1.0, 0.0, 0.0, 0.0]
        - [0.0, 0.0, 1.0, 0.0]
        - [0.0, 0.0, 0.0, 1.0]
    joints: [0.3, -0.4]
obstacles:
  - name: table
    pose: {xyz: [0.0, 0.0, -0.02]}
    box: {size: [1.6, 1.0, 0.04]}
  - name: post
    pose: {xyz: [0.0, 0.4, 0.25]}
    cylinder: {radius: 0.03, length: 0.5}
  - name: lamp
    pose: {xyz: [0.3, -0.3, 0.8]}
    sphere: {radius: 0.08}
    occludes: false
  - name: wedge
    pose: {xyz: [0.2, 0.1, 0.0], rpy: [0.0, 0.0, 0.5]}
    mesh: {file: meshes/wedge.stl}
  - name: fixture
    pose: {xyz: [-0.2, 0.2, 0.0]}
    mesh: {file: meshes/tetra_mm.obj, scale: 0.001}
workspace:
  - {normal: [0.0, 0.0, 1.0], offset: 0.05}
  - {normal: [-1.0, 0.0, 0.0], offset: -0.8}
task:
  type: servoing
  frame: {xyz: [0.1, 0.0, 0.1], rpy: [0.0, 0.0, 0.3]}
  vertices:
    - [-0.05, -0.05, 0.0]
    - [0.05, -0.05, 0.0]
    - [0.05, 0.05, 0.0]
    - [-0.05, 0.05, 0.0]
    - [0.0, 0.0, 0.08]
    - [0.0, 0.0, 0.02]
  view:
    direction: [0.0, 1.0, 1.0]
    distance: [0.5, 0.9]
evaluator:
  weights: {occlusion: 2.0, clutter: 0.5}
  cutoff: 500.0
  clearance: 0.02
search:
  space: pose
  method: probabilistic
  max_evals: 400
  seed: 7
  distance_margin: 1.5
  max_rotation: 0.2

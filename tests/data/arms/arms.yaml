# The public seven-DoF arms of docs/arms.md, each loaded unmodified from its folder here and
# placed by `pingpong place` (over the first 100 balls of scenarios/data/rallies_subset.json),
# playing the 11 bundled serves (`--balls` replaces them, e.g. by the rally balls).

kuka_iiwa:
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: ../../../scenarios/data/serves.json
    count: 11
  predictor:
    strike_point: flight
  robot:
    model: kuka_iiwa/model.urdf
    base_frame: lbr_iiwa_link_0
    X_WB:
      translation: [0.2, -1.5, -0.28]
      rotation: !Rpy { deg: [0.0, 0.0, -45.0] }
    paddle_frame: lbr_iiwa_link_7
    X_FH:
      translation: [0.0, 0.0, 0.0]
      rotation: !Rpy { deg: [0.0, 0.0, 0.0] }
    base: fixed

franka_panda:
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: ../../../scenarios/data/serves.json
    count: 11
  predictor:
    strike_point: flight
  robot:
    model: franka_panda/panda.urdf
    base_frame: panda_link0
    X_WB:
      translation: [-0.25, -1.55, -0.36]
      rotation: !Rpy { deg: [0.0, 0.0, -45.0] }
    paddle_frame: panda_hand
    X_FH:
      translation: [0.0, 0.0, 0.0]
      rotation: !Rpy { deg: [90.0, -90.0, 0.0] }
    base: fixed

xarm7:
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: ../../../scenarios/data/serves.json
    count: 11
  predictor:
    strike_point: flight
  robot:
    model: xarm7/example-robot-data/robots/xarm_description/urdf/xarm7.urdf
    base_frame: link_base
    X_WB:
      translation: [-0.1, -1.55, -0.36]
      rotation: !Rpy { deg: [0.0, 0.0, -10.0] }
    paddle_frame: link7
    X_FH:
      translation: [0.0, 0.0, 0.0]
      rotation: !Rpy { deg: [90.0, -90.0, 0.0] }
    base: fixed
    packages: {example-robot-data: xarm7/example-robot-data}

kinova_gen3:
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: ../../../scenarios/data/serves.json
    count: 11
  predictor:
    strike_point: flight
  robot:
    model: kinova3/robot.xml
    base_frame: base
    X_WB:
      translation: [0.0, -1.5, 0.08]
      rotation: !Rpy { deg: [0.0, 0.0, 45.0] }
    paddle_frame: Bracelet_Link
    X_FH:
      translation: [0.0, 0.0, 0.0]
      rotation: !Rpy { deg: [90.0, -90.0, 0.0] }
    base: fixed

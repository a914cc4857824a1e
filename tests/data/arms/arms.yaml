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
      translation: [0.2, -1.5, -0.4]
      rotation: !Rpy { deg: [0.0, 0.0, 90.0] }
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
      translation: [-0.1, -1.6, -0.24]
      rotation: !Rpy { deg: [0.0, 0.0, -55.0] }
    paddle_frame: panda_hand
    X_FH:
      translation: [0.0, 0.0, 0.0]
      rotation: !Rpy { deg: [90.0, -90.0, 0.0] }
    base: fixed
    # Its links' inertias are placeholders (0.1 kg m^2 each, beyond what their meshes can
    # hold): replaced by their meshes' (docs/arms.md).
    fix_inertia: true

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
      translation: [0.15, -1.5, -0.08]
      rotation: !Rpy { deg: [0.0, 0.0, -170.0] }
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
      translation: [0.0, -1.5, -0.28]
      rotation: !Rpy { deg: [0.0, 0.0, 45.0] }
    paddle_frame: Bracelet_Link
    X_FH:
      translation: [0.0, 0.0, 0.0]
      rotation: !Rpy { deg: [0.0, 0.0, 0.0] }
    base: fixed
    # The file has none: Kinova's own Gen3 7-DoF description (ros_kortex) gives joints 1-4
    # 1.3963 rad/s and 5-7 1.2218 rad/s (docs/arms.md).
    velocity_limits: {Actuator1: 1.3963, Actuator2: 1.3963, Actuator3: 1.3963,
                      Actuator4: 1.3963, Actuator5: 1.2218, Actuator6: 1.2218,
                      Actuator7: 1.2218}

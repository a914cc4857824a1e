kinova_old:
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
    # The file has none: Kinova's own Gen3 7-DoF description (ros_kortex) gives joints 1-4
    # 1.3963 rad/s and 5-7 1.2218 rad/s (docs/arms.md).
    velocity_limits: {Actuator1: 1.3963, Actuator2: 1.3963, Actuator3: 1.3963,
                      Actuator4: 1.3963, Actuator5: 1.2218, Actuator6: 1.2218,
                      Actuator7: 1.2218}

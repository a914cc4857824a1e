# Named strike scenarios (pingpong.scenario.Scenario). Fields left out keep their defaults.
# Units: metres, seconds, radians; frame W (table centre, y toward the opponent, z up).
# Ball sources are tagged: !RallyFile {...} (the default), !Launcher {...}, !PaperPoints {...},
# !Strokes {...}.

# Real rally balls (a subset of DeepMind's recorded rallies, see scenarios/data/README.md),
# played by the humanoid with footwork: a stepping base (2 m/s, 10 m/s^2 across; the limits
# and their sources in pingpong.robot.SteppingParams), a lean of the trunk over the table of
# up to 30 deg for short balls, and the striking point chosen on the predicted flight.
rally:
  description: "100 real rally balls (DeepMind's recordings) against the stepping, leaning humanoid"
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: data/rallies_subset.json    # relative to this file's folder
    count: 100
  predictor:
    strike_point: flight
  robot:
    base: stepping
    stepping:
      lean_range_deg: [0.0, 30.0]

# The 11 real serves of the full rally data (data/serves.json, see data/README.md) against
# `rally`'s robot. Three are short serves that bounce twice on the robot's half unless taken
# over the table: the robot steps toward it and leans (the first serve, 5509, is one).
rally_serves:
  description: "the 11 real serves of the rally data against rally's humanoid"
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: data/serves.json
    count: 11
  predictor:
    strike_point: flight
  robot:
    base: stepping
    stepping:
      lean_range_deg: [0.0, 30.0]

# Elite strokes as incoming balls (pingpong.ball.Strokes: topspin drives, backspin pushes,
# sidespin serves; speed median 9 m/s, p90 18, up to 28; spin median 280 rad/s, p90 700, up
# to 1,100; landing spread over the robot's half) against `rally`'s robot.
elite:
  description: "60 elite strokes (topspin drives, backspin pushes, sidespin serves) against rally's humanoid"
  random_seed: 0
  method: sadmp
  balls: !Strokes
    count: 60
  estimator:
    init_spin_sigma: 240.0    # rad/s, the prior of each spin component (their RMS over 200 strokes: 238)
  predictor:
    strike_point: flight
  robot:
    base: stepping
    stepping:
      lean_range_deg: [0.0, 30.0]

# `rally` with the loop's latencies at 20 ms end to end: the camera's 10 ms (its default), a
# modelled 5 ms of planning (a plan takes effect 5 ms after its capture), and a 5 ms actuation
# delay (the reference reaches the controller 5 ms after it is sent).
rally_latency20:
  description: "rally with 20 ms end to end: camera 10 ms, planning 5 ms, actuation 5 ms"
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: data/rallies_subset.json
    count: 100
  predictor:
    strike_point: flight
  robot:
    base: stepping
    stepping:
      lean_range_deg: [0.0, 30.0]
  camera:
    latency: 0.01
  latency:
    planning: 0.005
    planning_mode: fixed
    actuation: 0.005

# `rally` with no latency anywhere (the camera's sample reaches the estimator at once).
rally_latency0:
  description: "rally with no latency anywhere"
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: data/rallies_subset.json
    count: 100
  predictor:
    strike_point: flight
  robot:
    base: stepping
    stepping:
      lean_range_deg: [0.0, 30.0]
  camera:
    latency: 0.0

# The same balls for the humanoid on a fixed base, striking on the virtual plane y = -1.5 m
# (the pipeline before footwork, with the mirror-law face; kept for comparison).
rally_fixed:
  description: "the rally balls for the humanoid on a fixed base, striking on the plane y = -1.5 m"
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: data/rallies_subset.json
    count: 100
  striking:
    face_rule: mirror

# The same balls for a second arm: a seven-DoF industrial arm (models/industrial) on a fixed
# 0.7 m pedestal behind the middle of the table, the paddle on its tool flange (the handle
# along the flange's z, the forehand face's normal along -y of the flange).
rally_industrial:
  description: "the rally balls for a seven-DoF industrial arm on a fixed pedestal"
  random_seed: 0
  method: sadmp
  balls: !RallyFile
    file: data/rallies_subset.json
    count: 100
  predictor:
    strike_point: flight
  robot:
    model: package://pingpong_models/industrial/industrial_arm.urdf
    base_frame: pedestal
    X_WB:
      translation: [0.0, -1.95, -0.76]
      rotation: !Rpy { deg: [0.0, 0.0, 90.0] }
    paddle_frame: tool_flange
    X_FH:
      translation: [0.0, 0.0, 0.0]
      rotation: !Rpy { deg: [90.0, -90.0, 0.0] }
    base: fixed

# A seeded ball launcher on the opponent's side (uniform draws in the ranges below): launch
# point, first bounce on the robot's half (aimed at the arm's side of the table, x_W 0.1 m on
# average), flight time to that bounce, spin. The initial velocity is solved by shooting.
launcher:
  description: "50 seeded launcher balls aimed at the arm's side of the table"
  random_seed: 1
  method: sadmp
  balls: !Launcher
    count: 50
    p_min: [-0.2, 1.3, 0.15]      # m, launch point corners in W
    p_max: [0.4, 1.6, 0.35]
    bounce_min: [-0.1, -0.9]      # m, first bounce (x, y) corners in W
    bounce_max: [0.3, -0.5]
    flight_time_min: 0.35         # s, launch to first bounce
    flight_time_max: 0.5
    spin_max: 30.0                # rad/s, each spin component uniform in +-spin_max

# Balls whose flights bounce once on the robot's half, then pass the paper's three new striking
# points (frame R, NOTES.md) near their apex; count cycles through the three points. Launch box
# and spin: the defaults of !PaperPoints.
paper_table_tennis:
  description: "balls through the paper's three new striking points (Zhao et al. 2014)"
  random_seed: 2
  method: sadmp
  balls: !PaperPoints
    count: 3

# Named strike scenarios (pingpong.scenario.Scenario). Fields left out keep their defaults.
# Units: metres, seconds, radians; frame W (table centre, y toward the opponent, z up).

# Real rally balls (a subset of DeepMind's recorded rallies, see scenarios/data/README.md).
rally:
  random_seed: 0
  method: sadmp
  balls:
    kind: file
    file: scenarios/data/rallies_subset.json
    count: 100

# A seeded ball launcher on the opponent's side; ranges in balls.launcher.
launcher:
  random_seed: 1
  method: sadmp
  balls:
    kind: launcher
    count: 50

# Balls whose flights pass the paper's three new striking points (frame R, NOTES.md).
paper_table_tennis:
  random_seed: 2
  method: sadmp
  balls:
    kind: paper_points
    count: 3

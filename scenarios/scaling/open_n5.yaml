# yaml-language-server: $schema=../scenario.schema.json
# Scaling study, open floor: the team of scaling/n5.yaml on a 14 m x 8 m floor with one
# pillar to pass and no doors, so that every team meets the same, loose geometry and the
# per-horizon cost shows the effect of the team size alone (scenarios/README.md).
name: scaling_open_n5
world:
  bounds: [0.0, 0.0, 14.0, 8.0]
  obstacles:
    # a 1.2 m x 1.2 m pillar on the straight line from start to goal
    - [[6.4, 3.4], [7.6, 3.4], [7.6, 4.6], [6.4, 4.6]]
task:
  start: [2.0, 4.0, 0.0]
  goal: [12.0, 4.0, 0.0]
team:
  object:
    # regular 5-gon of circumradius 0.35 m grasped at its vertices
    vertices: [[0.35, 0.0], [0.108155948031, 0.332869780703], [-0.283155948031, 0.205724838302], [-0.283155948031, -0.205724838302], [0.108155948031, -0.332869780703]]
    grasps:
      - {point: [0.35, 0.0], angle: 0.0}
      - {point: [0.108155948031, 0.332869780703], angle: 1.256637061436}
      - {point: [-0.283155948031, 0.205724838302], angle: 2.513274122872}
      - {point: [-0.283155948031, -0.205724838302], angle: 3.769911184308}
      - {point: [0.108155948031, -0.332869780703], angle: 5.026548245744}

# yaml-language-server: $schema=../scenario.schema.json
# Scaling study, open floor: the team of scaling/n2.yaml on a 14 m x 8 m floor with one
# pillar to pass and no doors, so that every team meets the same, loose geometry and the
# per-horizon cost shows the effect of the team size alone (scenarios/README.md).
name: scaling_open_n2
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
    # a 0.5 m x 0.3 m plate grasped at the middle of its short edges
    vertices: [[-0.25, -0.15], [0.25, -0.15], [0.25, 0.15], [-0.25, 0.15]]
    grasps:
      - {point: [0.25, 0.0], angle: 0.0}
      - {point: [-0.25, 0.0], angle: 3.141592653589793}

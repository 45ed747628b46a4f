# yaml-language-server: $schema=../scenario.schema.json
# Scaling study, open floor: the team of scaling/n8.yaml on a 14 m x 8 m floor with one
# pillar to pass and no doors, so that every team meets the same, loose geometry and the
# per-horizon cost shows the effect of the team size alone (scenarios/README.md).
name: scaling_open_n8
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
    # regular 8-gon of circumradius 0.5 m grasped at its vertices
    vertices: [[0.5, 0.0], [0.353553390593, 0.353553390593], [0.0, 0.5], [-0.353553390593, 0.353553390593], [-0.5, 0.0], [-0.353553390593, -0.353553390593], [-0.0, -0.5], [0.353553390593, -0.353553390593]]
    grasps:
      - {point: [0.5, 0.0], angle: 0.0}
      - {point: [0.353553390593, 0.353553390593], angle: 0.785398163397}
      - {point: [0.0, 0.5], angle: 1.570796326795}
      - {point: [-0.353553390593, 0.353553390593], angle: 2.356194490192}
      - {point: [-0.5, 0.0], angle: 3.14159265359}
      - {point: [-0.353553390593, -0.353553390593], angle: 3.926990816987}
      - {point: [-0.0, -0.5], angle: 4.712388980385}
      - {point: [0.353553390593, -0.353553390593], angle: 5.497787143782}

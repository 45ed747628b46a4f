# yaml-language-server: $schema=../scenario.schema.json
# Scaling study: the case-1 map and obstacle with a team of 8 MMRs. The object that
# gives 8 robots room (their convex cones) makes the formation too wide for the 1.5 m and
# 1.85 m doors, so both doors are widened to 2.6 m and the shelves removed here (walls moved, the rest
# of the map equal). Geometry and the reasons for it: scenarios/README.md.
name: scaling_n8
world:
  bounds: [0.0, 0.0, 8.0, 8.0]
  obstacles:
    # wall A with a 2.6 m door between x = 1.7 and x = 4.3
    - [[0.0, 2.9], [1.7, 2.9], [1.7, 3.1], [0.0, 3.1]]
    - [[4.3, 2.9], [8.0, 2.9], [8.0, 3.1], [4.3, 3.1]]
    # wall B with a 2.6 m door between y = 4.4 and y = 7.0
    - [[4.9, 3.1], [5.1, 3.1], [5.1, 4.4], [4.9, 4.4]]
    - [[4.9, 7.0], [5.1, 7.0], [5.1, 8.0], [4.9, 8.0]]
task:
  start: [1.2, 1.2, 0.0]
  goal: [6.8, 6.8, 0.0]
dynamic_obstacles:
  - position: [2.4, 1.0]
    velocity: [0.045, 0.090]
    radius: 0.25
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

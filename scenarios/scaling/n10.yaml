# yaml-language-server: $schema=../scenario.schema.json
# Scaling study: the case-1 map and obstacle with a team of 10 MMRs. The object that
# gives 10 robots room (their convex cones) makes the formation too wide for the 1.5 m and
# 1.85 m doors, so both doors are widened to 2.6 m and the shelves removed here (walls moved, the rest
# of the map equal). Geometry and the reasons for it: scenarios/README.md.
name: scaling_n10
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
  # case 1's obstacle and velocity, started 0.15 m further along x: at case 1's [2.4, 1.0]
  # it would start 7 mm from the ten-robot start formation, inside d_safe_dyn (0.1 m)
  - position: [2.55, 1.0]
    velocity: [0.045, 0.090]
    radius: 0.25
team:
  object:
    # regular 10-gon of circumradius 0.6 m grasped at its vertices
    vertices: [[0.6, 0.0], [0.485410196625, 0.352671151375], [0.185410196625, 0.570633909777], [-0.185410196625, 0.570633909777], [-0.485410196625, 0.352671151375], [-0.6, 0.0], [-0.485410196625, -0.352671151375], [-0.185410196625, -0.570633909777], [0.185410196625, -0.570633909777], [0.485410196625, -0.352671151375]]
    grasps:
      - {point: [0.6, 0.0], angle: 0.0}
      - {point: [0.485410196625, 0.352671151375], angle: 0.628318530718}
      - {point: [0.185410196625, 0.570633909777], angle: 1.256637061436}
      - {point: [-0.185410196625, 0.570633909777], angle: 1.884955592154}
      - {point: [-0.485410196625, 0.352671151375], angle: 2.513274122872}
      - {point: [-0.6, 0.0], angle: 3.14159265359}
      - {point: [-0.485410196625, -0.352671151375], angle: 3.769911184308}
      - {point: [-0.185410196625, -0.570633909777], angle: 4.398229715026}
      - {point: [0.185410196625, -0.570633909777], angle: 5.026548245744}
      - {point: [0.485410196625, -0.352671151375], angle: 5.654866776462}

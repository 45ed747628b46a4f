# yaml-language-server: $schema=../scenario.schema.json
# Scaling study: the case-1 map and obstacle with a team of 2 MMRs. Geometry and the reasons for it: scenarios/README.md.
name: scaling_n2
world:
  bounds: [0.0, 0.0, 8.0, 8.0]
  obstacles:
    # wall A with the 1.5 m door between x = 2.25 and x = 3.75
    - [[0.0, 2.9], [2.25, 2.9], [2.25, 3.1], [0.0, 3.1]]
    - [[3.75, 2.9], [8.0, 2.9], [8.0, 3.1], [3.75, 3.1]]
    # wall B with the 1.85 m door between y = 5.0 and y = 6.85
    - [[4.9, 3.1], [5.1, 3.1], [5.1, 5.0], [4.9, 5.0]]
    - [[4.9, 6.85], [5.1, 6.85], [5.1, 8.0], [4.9, 8.0]]
    # shelves
    - [[5.0, 1.2], [7.0, 1.2], [7.0, 1.8], [5.0, 1.8]]
    - [[0.8, 5.6], [2.2, 5.6], [2.2, 6.2], [0.8, 6.2]]
    - [[6.4, 4.0], [7.6, 4.0], [7.6, 4.6], [6.4, 4.6]]
task:
  start: [1.2, 1.2, 0.0]
  goal: [6.8, 6.8, 0.0]
dynamic_obstacles:
  - position: [2.4, 1.0]
    velocity: [0.045, 0.090]
    radius: 0.25
team:
  object:
    # a 0.5 m x 0.3 m plate grasped at the middle of its short edges
    vertices: [[-0.25, -0.15], [0.25, -0.15], [0.25, 0.15], [-0.25, 0.15]]
    grasps:
      - {point: [0.25, 0.0], angle: 0.0}
      - {point: [-0.25, 0.0], angle: 3.141592653589793}

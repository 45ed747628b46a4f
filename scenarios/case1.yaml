# yaml-language-server: $schema=scenario.schema.json
# Case 1 of the paper: a warehouse-like map with two doorways (1.5 m and 1.85 m) and one
# dynamic obstacle, retimed to meet the team just after the first door as in the paper's
# Fig. 5c (the paper's velocity; its start moved). Geometry, timing and the reasons for
# them: scenarios/README.md.
name: case1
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
  - position: [2.45, 2.65]
    velocity: [0.045, 0.090]
    radius: 0.25

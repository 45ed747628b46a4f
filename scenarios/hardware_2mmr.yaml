# yaml-language-server: $schema=scenario.schema.json
# The paper's hardware setup: a 4 m x 4 m lab, two holonomic MMRs carrying a plate whose
# grasp points are 0.25 m apart, two static boxes and one walking obstacle.
name: hardware_2mmr
world:
  bounds: [0.0, 0.0, 4.0, 4.0]
  obstacles:
    - [[1.6, 1.5], [2.4, 1.5], [2.4, 2.1], [1.6, 2.1]]
    - [[2.9, 2.5], [4.0, 2.5], [4.0, 2.8], [2.9, 2.8]]
task:
  start: [0.7, 0.7, 0.0]
  goal: [3.3, 3.3, 0.0]
dynamic_obstacles:
  # a person walking diagonally across the path, crossing it at about t = 19 s
  - position: [3.3, 3.9]
    velocity: [-0.06, -0.05]
    radius: 0.2
team:
  object:
    # 0.25 m x 0.20 m plate, grasped at the middle of its short edges (0.25 m apart)
    vertices: [[-0.125, -0.1], [0.125, -0.1], [0.125, 0.1], [-0.125, 0.1]]
    grasps:
      - {point: [0.125, 0.0], angle: 0.0}
      - {point: [-0.125, 0.0], angle: 3.141592653589793}
  robot:
    # joint 5 of the hardware arm is fixed: the EE yaw relative to the arm is always 0
    q3: {lower: 0.0, upper: 0.0}

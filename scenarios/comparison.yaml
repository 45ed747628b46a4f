# yaml-language-server: $schema=scenario.schema.json
# The paper's comparison with Alonso-Mora et al.: the obstacle trajectory of its Table 5
# run, p = [0.5 + 0.056 t, 1.0 - 0.112 t] m, crossing the formation's way. The paper does
# not give the map; this is an 8 m x 6 m room with two boxes, start and goal on either
# side of the obstacle's track (see scenarios/README.md).
name: comparison
world:
  bounds: [-2.0, -3.0, 6.0, 3.0]
  obstacles:
    - [[1.8, 1.2], [3.0, 1.2], [3.0, 2.2], [1.8, 2.2]]
    - [[-1.6, 0.6], [-0.6, 0.6], [-0.6, 1.6], [-1.6, 1.6]]
task:
  start: [-1.0, -1.5, 0.0]
  goal: [4.5, 1.0, 0.0]
dynamic_obstacles:
  - position: [0.5, 1.0]
    velocity: [0.056, -0.112]
    radius: 0.25

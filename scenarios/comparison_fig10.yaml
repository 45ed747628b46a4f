# yaml-language-server: $schema=scenario.schema.json
# The paper's Fig. 10 situation (Figs. 9-10, "Comparative Analysis"): on the map of
# comparison.yaml, the moving obstacle crosses the formation's way head-on, so that about
# 14 s in no position-time convex region over the horizon holds the formation and the
# Alonso-Mora baseline (planner.algorithm: alonso_mora) fails; mmr's NMPC passes (see
# scenarios/README.md).
name: comparison_fig10
world:
  bounds: [-2.0, -3.0, 6.0, 3.0]
  obstacles:
    - [[1.8, 1.2], [3.0, 1.2], [3.0, 2.2], [1.8, 2.2]]
    - [[-1.6, 0.6], [-0.6, 0.6], [-0.6, 1.6], [-1.6, 1.6]]
task:
  start: [-1.0, -1.5, 0.0]
  goal: [4.5, 1.0, 0.0]
dynamic_obstacles:
  - position: [3.0, 1.0]
    velocity: [-0.143, -0.186]
    radius: 0.25

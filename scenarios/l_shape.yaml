# yaml-language-server: $schema=scenario.schema.json
# An L-shaped counter (one non-convex polygon) between the start and the goal. With the
# default `world.non_convex: split` the planner uses two convex pieces whose union is the L;
# with `hull` it uses the L's convex hull and gives up the free triangle in its corner.
name: l_shape
world:
  bounds: [0.0, 0.0, 8.0, 8.0]
  obstacles:
    - [[2.5, 2.6], [5.6, 2.6], [5.6, 3.4], [3.3, 3.4], [3.3, 5.8], [2.5, 5.8]]
  non_convex: split
task:
  start: [1.2, 1.2, 0.0]
  goal: [6.8, 6.8, 0.0]

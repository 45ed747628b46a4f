# yaml-language-server: $schema=scenario.schema.json
# A U-shaped bay (one non-convex polygon, opening to the top) on the straight line from the
# start to the goal. `split` keeps the bay free (three convex pieces); `hull` closes it.
name: u_shape
world:
  bounds: [0.0, 0.0, 8.0, 8.0]
  obstacles:
    - [[2.4, 3.0], [5.6, 3.0], [5.6, 5.4], [4.9, 5.4], [4.9, 3.7], [3.1, 3.7], [3.1, 5.4], [2.4, 5.4]]
  non_convex: split
task:
  start: [4.0, 1.2, 0.0]
  goal: [4.0, 6.8, 0.0]

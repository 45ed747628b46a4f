# yaml-language-server: $schema=scenario.schema.json
# A pallet dropped in the aisle while the team moves: a 1.2 m x 0.8 m pallet appears at
# t = 10 s on the straight path the team planned (world.appearing_obstacles). The team
# plans anew from where it is, around the pallet, and reaches the goal. Geometry:
# scenarios/README.md.
name: pallet_drop
world:
  bounds: [0.0, 0.0, 10.0, 6.0]
  obstacles:
    # shelves along the walls
    - [[2.0, 0.0], [6.0, 0.0], [6.0, 0.6], [2.0, 0.6]]
    - [[4.0, 5.4], [8.0, 5.4], [8.0, 6.0], [4.0, 6.0]]
  appearing_obstacles:
    # the pallet, across the path between the start and the goal
    - t: 10.0
      vertices: [[4.9, 2.6], [6.1, 2.6], [6.1, 3.4], [4.9, 3.4]]
task:
  start: [1.5, 3.0, 0.0]
  goal: [8.5, 3.0, 0.0]

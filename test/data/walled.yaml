# A request that passes every check before the search and has no plan: a wall
# taller than the bounds stands between the start and the goal, so the search
# runs until its time limit. Used by the reliability tests of the ROS node.
name: walled
environment:
  name: walled_table
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: wall, friction: 0.5, vertices: [[2.0, 0.0], [2.3, 0.0], [2.3, 6.0], [2.0, 6.0]]}
object:
  name: square
  mass: 1.0
  friction: 1.0
  polygons:
    - [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
drones:
  - {name: drone_0, mass: 0.5, max_thrust: 20.0, max_tilt: 0.7, cable_length: 1.0, attachment: [0.0, 0.5]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  "1":
    description: The square on the table left of the wall, the goal on the table right of it.
    start: [0.5, 0.5, 0.0]
    goal: [4.5, 0.5, 0.0]

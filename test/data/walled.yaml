# A request that passes every check before the search and has no plan, so the
# search runs until its time limit (the reliability tests of the ROS node and
# the CLI use it). A wall 2 m high stands between the start and the goal on
# the table; the way over it is open (not walled off: enclosure.py), but the
# square (2.5 kg, 24.5 N) is too heavy for its two drones (1 kg each, 20 N of
# thrust) to lift: they give at most 2 (20 - 9.81) = 20.4 N, and even leaning
# on the wall's face (friction 0.5 of the push they pull against it) at most
# 20.4 (cos 0.7 + 0.5 sin 0.7) = 22.2 N; tipped against the wall with a
# corner on the table its top reaches 1.41 m. They can drag it on the table
# (the table then carries the rest), but not over the wall.
name: walled
environment:
  name: walled_table
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: wall, friction: 0.5, vertices: [[2.0, 0.0], [2.3, 0.0], [2.3, 2.0], [2.0, 2.0]]}
object:
  name: square
  mass: 2.5
  friction: 1.0
  polygons:
    - [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
drones:
  - {name: drone_0, mass: 1.0, max_thrust: 20.0, max_tilt: 0.7, cable_length: 1.0, attachment: [-0.5, 0.5]}
  - {name: drone_1, mass: 1.0, max_thrust: 20.0, max_tilt: 0.7, cable_length: 1.0, attachment: [0.5, 0.5]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  "1":
    description: The square on the table left of the wall, the goal on the table right of it.
    start: [0.5, 0.5, 0.0]
    goal: [4.5, 0.5, 0.0]

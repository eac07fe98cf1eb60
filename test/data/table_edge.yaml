# A box taken off a table's edge onto the floor beside it: while the box
# leaves the table, the table's corner touches the box's bottom face, and
# the box slides past that corner (a contact fixed in the world, not on
# the object), which the flight check must not take for an unplanned
# contact or a lift-off.
#
# Environment: the floor (mu_env 0.5) and a table x = 0.0..1.0, top at
# y = 0.6 (mu_env 0.4).
# Object: a box 0.4 m x 0.4 m, 1.0 kg, mu_obj 1.0, body frame at its
# centre (resting on the table y = 0.8, on the floor y = 0.2).
# Drones: two standard drones on the top corners (+-0.2, 0.2).
name: table_edge
environment:
  name: floor_and_table
  shapes:
    - {name: floor, friction: 0.5, vertices: [[-1.5, -1.0], [6.0, -1.0], [6.0, 0.0], [-1.5, 0.0]]}
    - {name: table, friction: 0.4, vertices: [[0.0, 0.0], [1.0, 0.0], [1.0, 0.6], [0.0, 0.6]]}
object:
  name: box
  mass: 1.0
  friction: 1.0
  polygons:
    - [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.2, 0.2]}
  - {name: drone_1, model: standard, attachment: [0.2, 0.2]}
bounds: {x: [-1.0, 5.0], y: [0.0, 4.0]}
variants:
  off-the-edge:
    description: >
      From resting on the table at x = 0.5 to resting on the floor at
      x = 1.8, always touching: slid over the table's edge and down.
    start: [0.5, 0.8, 0.0]
    goal: [1.8, 0.2, 0.0]
    require_contact: true

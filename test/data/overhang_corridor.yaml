# A box dragged along the floor under a low overhang (a shelf sticking out
# of a wall with nothing under it: a ceiling-less corridor 1.0 m high
# between the floor and the shelf's underside).
#
# Environment: the floor (mu_env 0.4, polished concrete) and an overhang
# from x = 2.4 to 3.6, its underside at y = 1.0 and its top at y = 1.6.
# (0.6 m thick, so that no drone fits straight above a hook under it.)
# Object: a box 0.6 m wide, 0.4 m tall, 0.8 kg, mu_obj 1.0 (mu = 0.4),
# body frame at its centre, resting y = 0.2.
# Drones: two standard drones (1 m cables) on the top corners (+-0.3, 0.2).
# No drone fits over the box under the shelf (the cable would pass through
# it), so with the box in the middle (x = 3.0) each drone must be outside
# the overhang, pulling along a cable that passes under the shelf's corner:
# from (3.3, 0.4) the cable may rise at most 2 in 1 to pass below
# (3.6, 1.0), so the drone is at least 0.447 m out and at most 0.894 m up,
# e.g. (3.75, 1.29); drone 1 mirrors it. Cables then pull 27 deg off the
# vertical, outwards; friction and weight hold the box between them.
name: overhang_corridor
environment:
  name: floor_and_overhang
  shapes:
    - {name: floor, friction: 0.4, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: overhang, friction: 0.5, vertices: [[2.4, 1.0], [3.6, 1.0], [3.6, 1.6], [2.4, 1.6]]}
object:
  name: box
  mass: 0.8
  friction: 1.0
  polygons:
    - [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.3, 0.2]}
  - {name: drone_1, model: standard, attachment: [0.3, 0.2]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  drag-through:
    description: >
      Drag the box along the floor from x = 0.5 to x = 5.5, under the
      overhang, always touching the floor.
    start: [0.5, 0.2, 0.0]
    goal: [5.5, 0.2, 0.0]
    require_contact: true
  park-under:
    description: >
      From resting at x = 0.5 to resting in the middle under the overhang
      (x = 3.0): the drones end on both sides of it.
    start: [0.5, 0.2, 0.0]
    goal: [3.0, 0.2, 0.0]

# An upside-down T (bar on the floor, stem up) slid into a corner against a
# wall by two drones (a world a user wrote; test_feasibility.py: in the corner
# the right drone, above the bar's end at the wall, cannot hang there).
# Environment: floor (mu 0.4) and a wall x = 4.0..4.5, 2.5 m high (mu 0.5).
# Object: bar 1.2 x 0.25 under a stem 0.3 x 0.5, 1.2 kg; body frame at the
# bar's bottom middle (resting y = 0). In the corner the bar's right end
# touches the wall: x = 3.4.
# Drones: two standard drones on the bar's top corners (+-0.6, 0.25).
name: tee_corner
environment:
  name: floor_and_wall
  shapes:
    - {name: floor, friction: 0.4, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: wall, friction: 0.5, vertices: [[4.0, 0.0], [4.5, 0.0], [4.5, 2.5], [4.0, 2.5]]}
object:
  name: inverted_tee
  mass: 1.2
  friction: 1.0
  polygons:
    - [[-0.6, 0.0], [0.6, 0.0], [0.6, 0.25], [-0.6, 0.25]]
    - [[-0.15, 0.25], [0.15, 0.25], [0.15, 0.75], [-0.15, 0.75]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.6, 0.25]}
  - {name: drone_1, model: standard, attachment: [0.6, 0.25]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  slide-into-corner:
    description: Slide the T along the floor from x = 0.8 into the corner (x = 3.4), always in contact.
    start: [0.8, 0.0, 0.0]
    goal: [3.4, 0.0, 0.0]
    require_contact: true
  pull-out-of-corner:
    description: From the corner back out to x = 0.8, free motion.
    start: [3.4, 0.0, 0.0]
    goal: [0.8, 0.0, 0.0]

# A box taken down from a high bookcase to the floor by two drones (a world a user wrote;
# test_default_planner.py: a landing that slid a contact off the bookcase's front face).
# Environment: floor (mu 0.5) and a bookcase block x = -1.5..1.0, 1.5 m
# high (wood, mu 0.5).
# Object: box 0.5 m x 0.4 m, 0.8 kg, centre frame; resting on the bookcase
# y = 1.7, on the floor y = 0.2. Drones on the top corners.
name: shelf_lower
environment:
  name: floor_and_bookcase
  shapes:
    - {name: floor, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: bookcase, friction: 0.5, vertices: [[-1.5, 0.0], [1.0, 0.0], [1.0, 1.5], [-1.5, 1.5]]}
object:
  name: box
  mass: 0.8
  friction: 1.0
  polygons:
    - [[-0.25, -0.2], [0.25, -0.2], [0.25, 0.2], [-0.25, 0.2]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.25, 0.2]}
  - {name: drone_1, model: standard, attachment: [0.25, 0.2]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  lower-to-floor:
    description: From the bookcase top (x = 0.4) to the floor at x = 3.0, free motion.
    start: [0.4, 1.7, 0.0]
    goal: [3.0, 0.2, 0.0]
  down-the-front:
    description: From the bookcase top to the floor against its front (x = 1.25), always in contact (slid off the top and down the front face).
    start: [0.4, 1.7, 0.0]
    goal: [1.25, 0.2, 0.0]
    require_contact: true
  goal-in-bookcase:
    expect: refused
    description: Impossible, the goal (x = 0.0, y = 0.8) is inside the bookcase.
    start: [0.4, 1.7, 0.0]
    goal: [0.0, 0.8, 0.0]

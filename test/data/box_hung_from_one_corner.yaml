# A box whose two hooks sit side by side near its top-left corner, carried
# over a block (a world a user wrote; test_default_planner.py): in the air
# the cables hold it only turned about -45 degrees, its centre of mass under
# the hooks, so it must be tipped onto that angle, lifted and carried over
# the block, and set down level on the far side.
# Environment: ground (mu 0.5) and a block x = 3.0..3.5, 0.5 m high.
# Object: box 0.6 x 0.6 of 1 kg, body frame at its centre.
# Drones: two standard drones, hooks at (-0.3, 0.3) and (-0.25, 0.3).
name: box_hung_from_one_corner
environment:
  name: ground_and_block
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: block, friction: 0.5, vertices: [[3.0, 0.0], [3.5, 0.0], [3.5, 0.5], [3.0, 0.5]]}
object:
  name: box
  mass: 1.0
  friction: 1.0
  polygons:
    - [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]
drones:
  - {name: d0, model: standard, attachment: [-0.3, 0.3]}
  - {name: d1, model: standard, attachment: [-0.25, 0.3]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  over-the-block:
    description: From resting at x = 0.5 to resting level at x = 5.0, over the block.
    start: [0.5, 0.3, 0.0]
    goal: [5.0, 0.3, 0.0]

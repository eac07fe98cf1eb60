# A small block whose centre a request can put exactly at the box's centre: the two shapes' centres
# coincide, where the collision library gives no normal and no depth. Used by test_contacts.py.
name: hidden_block
environment:
  name: ground_and_small_block
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: block, friction: 0.5, vertices: [[2.9, 1.45], [3.1, 1.45], [3.1, 1.55], [2.9, 1.55]]}
object:
  name: box
  mass: 1.0
  friction: 1.0
  polygons:
    - [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.3, 0.2]}
  - {name: drone_1, model: standard, attachment: [0.3, 0.2]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  start-centred:
    description: The block exactly at the box's centre at the start.
    start: [3.0, 1.5, 0.0]
    goal: [5.0, 1.5, 0.0]
  goal-centred:
    description: The block exactly at the box's centre at the goal.
    start: [0.5, 0.2, 0.0]
    goal: [3.0, 1.5, 0.0]

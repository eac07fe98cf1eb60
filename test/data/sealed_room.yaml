# A room with walls and a roof and no opening (a user's impossible request):
# the box fits inside, but nothing gets in. Its variants: the goal inside
# the room (walled off), and the goal outside it.
name: sealed_room
environment:
  name: sealed_room
  shapes:
    - {name: floor, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: left_wall,  friction: 0.5, vertices: [[3.0, 0.0], [3.2, 0.0], [3.2, 3.0], [3.0, 3.0]]}
    - {name: right_wall, friction: 0.5, vertices: [[5.8, 0.0], [6.0, 0.0], [6.0, 3.0], [5.8, 3.0]]}
    - {name: roof,       friction: 0.5, vertices: [[3.0, 3.0], [6.0, 3.0], [6.0, 3.2], [3.0, 3.2]]}
object:
  name: box
  mass: 1.0
  friction: 1.0
  polygons:
    - [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]
drones:
  - {name: d0, model: standard, attachment: [-0.3, 0.3]}
  - {name: d1, model: standard, attachment: [0.3, 0.3]}
bounds: {x: [-1.0, 7.5], y: [0.0, 4.0]}
variants:
  into-room:
    start: [1.0, 0.3, 0.0]
    goal: [4.5, 0.3, 0.0]
  beside-room:
    start: [1.0, 0.3, 0.0]
    goal: [2.2, 0.3, 0.0]

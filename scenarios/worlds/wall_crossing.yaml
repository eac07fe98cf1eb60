# A box carried over a wall, and slid up along the wall's face, by two
# drones.
#
# Environment: the ground (mu_env 0.5) and a wall 0.2 m thick and 1.5 m
# high at x = 3.0..3.2 (concrete, mu_env 0.6).
# Object: a box 0.6 m x 0.6 m of 1.0 kg, mu_obj 1.0 (so mu = 0.6 against
# the wall), body frame at its centre. To pass over the wall its centre
# must rise above y = 1.8 with the drones a metre higher still (bounds to
# y = 4.5).
# Drones: two standard drones on the top face, at the left corner
# (-0.3, 0.3) and 0.15 m right of the middle (0.15, 0.3), 0.45 m apart.
# Against the wall (pose x = 2.7) the right attachment is 0.15 m from the
# wall's face, so that drone can hang straight above it (its body must
# stay 0.1 m off the wall; on the corner it could not even hover there);
# the left one pulls the box against the wall.
name: wall_crossing
environment:
  name: ground_and_wall
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: wall, friction: 0.6, vertices: [[3.0, 0.0], [3.2, 0.0], [3.2, 1.5], [3.0, 1.5]]}
object:
  name: box
  mass: 1.0
  friction: 1.0
  polygons:
    - [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.3, 0.3]}
  - {name: drone_1, model: standard, attachment: [0.15, 0.3]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.5]}
variants:
  over:
    description: >
      From resting left of the wall (x = 1.0) to resting right of it
      (x = 5.5): lifted over the 1.5 m wall, the box's bottom above 1.5 m
      and its drones above 2.4 m while it passes.
    start: [1.0, 0.3, 0.0]
    goal: [5.5, 0.3, 0.0]
  up-along:
    description: >
      Slide the box up the wall's face, always touching the environment:
      from resting on the ground against the wall (x = 2.7) to held against
      the wall with its bottom 0.6 m above the ground (y = 0.9), where the
      cables press it into the wall and the wall's friction (mu 0.6)
      carries part of the weight.
    start: [2.7, 0.3, 0.0]
    goal: [2.7, 0.9, 0.0]
    require_contact: true

# A long plank carried by six drones and laid across a gap between two
# blocks, like a bridge.
#
# Object: a plank 3.0 m long and 0.1 m thick of 3.0 kg (a scaffold board),
# mu_obj 0.8, body frame at its centre; lying flat its pose is y = 0.05
# on the ground and y = 0.65 on the blocks.
# Drones: six standard drones on the plank's top face at x = -1.25, -0.75,
# -0.25, 0.25, 0.75, 1.25 (0.5 m apart). Together 120 N of thrust for
# 29.4 N of plank and 29.4 N of drones.
# Environment: a ground (mu_env 0.5) from x = -4.5 to 8.0 and two blocks
# 0.6 m high (mu_env 0.6): x = 0.0..2.0 and x = 4.0..6.0, a gap of 2.0 m.
# Laid across, the plank rests 0.5 m on each block. The plank starts on the
# ground left of the blocks (x = -3.5..-0.5), so it must be lifted 0.6 m.
name: plank_six_drones
environment:
  name: two_blocks_and_gap
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-4.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-4.5, 0.0]]}
    - {name: left_block, friction: 0.6, vertices: [[0.0, 0.0], [2.0, 0.0], [2.0, 0.6], [0.0, 0.6]]}
    - {name: right_block, friction: 0.6, vertices: [[4.0, 0.0], [6.0, 0.0], [6.0, 0.6], [4.0, 0.6]]}
object:
  name: plank
  mass: 3.0
  friction: 0.8
  polygons:
    - [[-1.5, -0.05], [1.5, -0.05], [1.5, 0.05], [-1.5, 0.05]]
drones:
  - {name: drone_0, model: standard, attachment: [-1.25, 0.05]}
  - {name: drone_1, model: standard, attachment: [-0.75, 0.05]}
  - {name: drone_2, model: standard, attachment: [-0.25, 0.05]}
  - {name: drone_3, model: standard, attachment: [0.25, 0.05]}
  - {name: drone_4, model: standard, attachment: [0.75, 0.05]}
  - {name: drone_5, model: standard, attachment: [1.25, 0.05]}
bounds: {x: [-4.0, 7.5], y: [0.0, 4.0]}
variants:
  bridge:
    description: >
      Lay the plank across the gap: from lying on the ground at x = -2.0 to
      resting on both blocks at x = 3.0 (y = 0.65), level.
    start: [-2.0, 0.05, 0.0]
    goal: [3.0, 0.65, 0.0]
  tilted-lift:
    description: >
      Lift the plank into the air over the gap turned by 0.3 rad: from
      lying on the ground at x = -2.0 to x = 3.0, y = 2.0, theta = 0.3
      (its ends at y = 1.56 and 2.44, clear of the blocks); six cables on
      the top face hold it turned.
    start: [-2.0, 0.05, 0.0]
    goal: [3.0, 2.0, 0.3]

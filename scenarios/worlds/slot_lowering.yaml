# A box lowered by two drones into a slot between two blocks.
#
# Environment: the ground (mu_env 0.5) and two blocks 0.6 m high (wood,
# mu_env 0.5): the left one from x = -1.5 to 2.0, the right one from
# x = 2.7 to 8.0. Between them a slot 0.7 m wide and 0.6 m deep whose
# floor is the ground.
# Object: a box 0.5 m x 0.5 m of 0.8 kg, mu_obj 1.0, body frame at its
# centre. In the slot it has 0.1 m on each side and its top is 0.1 m below
# the blocks' tops; it enters only turned less than about 0.64 rad
# (0.5 (cos + sin) of the angle must stay under 0.7 m).
# Drones: two standard drones on the top corners (+-0.25, 0.25), 0.5 m
# apart; lowered into the slot the cables hang straight up out of it and
# the drones stay 0.9 m above the blocks.
name: slot_lowering
environment:
  name: two_blocks_and_slot
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: left_block, friction: 0.5, vertices: [[-1.5, 0.0], [2.0, 0.0], [2.0, 0.6], [-1.5, 0.6]]}
    - {name: right_block, friction: 0.5, vertices: [[2.7, 0.0], [8.0, 0.0], [8.0, 0.6], [2.7, 0.6]]}
object:
  name: small_box
  mass: 0.8
  friction: 1.0
  polygons:
    - [[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.25, 0.25]}
  - {name: drone_1, model: standard, attachment: [0.25, 0.25]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  lower-in:
    description: >
      From resting on the left block at x = 0.5 (y = 0.85) to resting on
      the slot's floor in its middle (x = 2.35, y = 0.25): lifted or slid
      to the edge, then lowered nearly level between the blocks.
    start: [0.5, 0.85, 0.0]
    goal: [2.35, 0.25, 0.0]
  lift-out:
    description: >
      The reverse: from the slot's floor (x = 2.35) up out of the slot to
      resting on the right block at x = 4.5 (y = 0.85).
    start: [2.35, 0.25, 0.0]
    goal: [4.5, 0.85, 0.0]
  goal-in-block:
    expect: refused
    description: >
      Impossible: the goal (x = 1.0, y = 0.25) lies inside the left block:
      the whole box is in it (0.5 m deep at least), and so is every pose
      within the goal radius.
    start: [0.5, 0.85, 0.0]
    goal: [1.0, 0.25, 0.0]

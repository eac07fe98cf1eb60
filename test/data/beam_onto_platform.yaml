# A 2.5 m x 0.2 m beam (1.2 kg) with only two drones of different models:
# a strong one (40 N) and a weak one (9 N, 0.4 kg), hooks off centre, to be
# set onto a 0.5 m platform whose top-left corner is at (5.0, 0.5). A user's
# world: its plan of seed 0 once lifted the beam so that the beam's
# bottom-right corner met the platform's corner 0.3 mm apart, and the flown
# beam snagged on it (test_default_planner.py).
name: long_beam_mixed
environment:
  name: yard_with_platform
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-2.0, -1.0], [9.0, -1.0], [9.0, 0.0], [-2.0, 0.0]]}
    - {name: platform, friction: 0.6, vertices: [[5.0, 0.0], [9.0, 0.0], [9.0, 0.5], [5.0, 0.5]]}
object:
  name: beam
  mass: 1.2
  friction: 1.0
  polygons:
    - [[-1.25, -0.1], [1.25, -0.1], [1.25, 0.1], [-1.25, 0.1]]
drones:
  - {name: strong, model: standard, mass: 0.8, max_thrust: 40.0, attachment: [-0.4, 0.1]}
  - {name: weak, model: standard, mass: 0.4, max_thrust: 9.0, attachment: [1.1, 0.1]}
bounds: {x: [-1.5, 8.5], y: [0.0, 4.0]}
variants:
  carry:
    start: [0.5, 0.1, 0.0]
    goal: [3.0, 0.1, 0.0]
  onto-platform:
    start: [0.5, 0.1, 0.0]
    goal: [6.5, 0.6, 0.0]
  lean-up:
    description: raise the right end, left end stays on the ground (theta 0.4)
    start: [0.5, 0.1, 0.0]
    goal: [0.3624, 0.5789, 0.4]
    require_contact: true

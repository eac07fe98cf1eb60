# A box pushed up a 20 degree ramp onto a platform by two drones, and left
# resting on the ramp.
#
# Environment: the ground (mu_env 0.5), a ramp rising 0.6 m over 1.65 m
# from x = 1.5 to 3.15 (0.3488 rad = 20 deg; mu_env 0.6, rubber-coated),
# and a platform 0.6 m high from x = 3.15 on (mu_env 0.5) abutting the
# ramp's high end.
# Object: a box 0.6 m x 0.6 m of 1.0 kg, mu_obj 1.0, body frame at its
# centre. On the ramp mu = 0.6 > tan(20 deg) = 0.364, so the box stays put
# on it without the drones.
# Drones: two standard drones on the top corners (+-0.3, 0.3), 0.6 m apart.
name: ramp_to_platform
environment:
  name: ramp_and_platform
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: ramp, friction: 0.6, vertices: [[1.5, 0.0], [3.15, 0.0], [3.15, 0.6]]}
    - {name: platform, friction: 0.5, vertices: [[3.15, 0.0], [8.0, 0.0], [8.0, 0.6], [3.15, 0.6]]}
object:
  name: box
  mass: 1.0
  friction: 1.0
  polygons:
    - [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.3, 0.3]}
  - {name: drone_1, model: standard, attachment: [0.3, 0.3]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  up-the-ramp:
    description: >
      From resting on the ground at x = 0.5 to resting on the platform at
      x = 5.0 (y = 0.9), always touching the environment: slid to the ramp,
      tilted onto it and slid up, then over the ramp's top edge onto the
      platform.
    start: [0.5, 0.3, 0.0]
    goal: [5.0, 0.9, 0.0]
    require_contact: true
  rest-on-ramp:
    description: >
      From resting on the ground at x = 0.5 to resting on the ramp's
      middle, turned with it (theta = 0.3488 rad, the face on the ramp
      whose point x = 2.3 is under the box's centre: pose x = 2.1975,
      y = 0.5728), where friction holds it alone.
    start: [0.5, 0.3, 0.0]
    goal: [2.1974771, 0.5728471, 0.348771]

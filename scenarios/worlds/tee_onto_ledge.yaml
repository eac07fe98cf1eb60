# A T-shaped load (non-convex: the union of two rectangles) lifted by three
# drones up onto a step 0.4 m high.
#
# Object: a stem 0.3 m wide and 0.5 m tall under a bar 1.2 m wide and
# 0.25 m thick, 1.5 kg (an aluminium sign on its post), mu_obj 1.0. The
# body frame is at the middle of the stem's foot, so standing on the
# ground the pose is y = 0 and on the step y = 0.4. Centre of mass 0.5 m
# above the foot, over the foot: the T stands by itself.
# Drones: three standard drones on the bar's top face at x = -0.5, 0 and
# 0.5 (0.5 m apart, cables hang apart).
# Environment: the ground (mu_env 0.5) and a step block from x = 2.5 on,
# 0.4 m high (concrete, mu_env 0.6). The bar's underside is 0.5 m above
# the foot, higher than the step: with the stem against the step's wall
# (pose x = 2.35) the bar overhangs the step and clears it by 0.1 m, so
# the T can be slid up that wall.
name: tee_onto_ledge
environment:
  name: ground_and_step
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: step, friction: 0.6, vertices: [[2.5, 0.0], [8.0, 0.0], [8.0, 0.4], [2.5, 0.4]]}
object:
  name: tee
  mass: 1.5
  friction: 1.0
  polygons:
    - [[-0.15, 0.0], [0.15, 0.0], [0.15, 0.5], [-0.15, 0.5]]
    - [[-0.6, 0.5], [0.6, 0.5], [0.6, 0.75], [-0.6, 0.75]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.5, 0.75]}
  - {name: drone_1, model: standard, attachment: [0.0, 0.75]}
  - {name: drone_2, model: standard, attachment: [0.5, 0.75]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  lift:
    description: >
      Climb the ledge, free motion: from standing on the ground at x = 1.0
      to standing on the step at x = 3.5 (y = 0.4), no rotation. Lifted
      over the step's edge or slid up its wall.
    start: [1.0, 0.0, 0.0]
    goal: [3.5, 0.4, 0.0]
  along-the-wall:
    description: >
      The same climb always touching the environment (require_contact):
      slide the T on its foot to the step, push the stem against the
      step's wall and slide it up the wall (cables pulling up and towards
      the wall, friction of the wall carrying part of the weight), then
      slide the foot onto the step top.
    start: [1.0, 0.0, 0.0]
    goal: [3.5, 0.4, 0.0]
    require_contact: true

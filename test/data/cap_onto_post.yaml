# A non-convex object over a post (a user's world): an upside-down U (a cap: top bar
# 0.8 x 0.1 on two legs 0.1 x 0.3) of 0.8 kg, to be put over a post 0.2 m wide and
# 0.6 m tall (x = 3.9..4.1). Body frame at the middle of the legs' feet; resting with
# the bar on the post the pose is (4.0, 0.3, 0), the legs beside the post with 0.2 m
# clearance. A plan that let a leg graze the post's corner 6.7 mm deep between two
# waypoints with no contact there (within max_penetration, the tolerance of a planned
# contact) passed the checker; flown, the cap caught on the post and ended 0.61 from
# its goal.
name: cap_onto_post
environment:
  name: floor_and_post
  shapes:
    - {name: floor, friction: 0.5, vertices: [[-1.5, -1.0], [8.5, -1.0], [8.5, 0.0], [-1.5, 0.0]]}
    - {name: post, friction: 0.5, vertices: [[3.9, 0.0], [4.1, 0.0], [4.1, 0.6], [3.9, 0.6]]}
object:
  name: cap
  mass: 0.8
  friction: 1.0
  polygons:
    - [[-0.4, 0.3], [0.4, 0.3], [0.4, 0.4], [-0.4, 0.4]]
    - [[-0.4, 0.0], [-0.3, 0.0], [-0.3, 0.3], [-0.4, 0.3]]
    - [[0.3, 0.0], [0.4, 0.0], [0.4, 0.3], [0.3, 0.3]]
drones:
  - {name: d0, model: standard, attachment: [-0.35, 0.4]}
  - {name: d1, model: standard, attachment: [0.35, 0.4]}
bounds: {x: [-1.0, 8.0], y: [0.0, 4.0]}
variants:
  lift-off:
    description: From sitting on the post to standing on its legs on the floor at x = 1.0.
    start: [4.0, 0.3, 0.0]
    goal: [1.0, 0.0, 0.0]
  put-on:
    description: From the floor at x = 1.0 onto the post.
    start: [1.0, 0.0, 0.0]
    goal: [4.0, 0.3, 0.0]

# Report section 5.3, figure 4.11: flip the square over a low bump.
name: square_over_bump
environment: ground_and_central_bump
object: square
drones:
  - {name: drone_0, model: standard, attachment: [-0.5, 0.5]}
  - {name: drone_1, model: standard, attachment: [0.5, 0.5]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  "1":
    description: >
      From resting left of the bump (x = 1.0) to resting right of it
      (x = 3.0) turned a quarter clockwise (-pi/2): the square is tipped
      over, using the bump, without lifting it. "At least one of the points
      of the object must be touching a surface" (require_contact).
    start: [1.0, 0.5, 0.0]
    goal: [3.0, 0.5, -1.5707963267948966]
    require_contact: true

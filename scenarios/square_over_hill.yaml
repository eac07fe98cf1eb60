# Report section 5.2, figure 4.10: carry the square over a central hill.
name: square_over_hill
environment: ground_and_central_hill
object: square
drones:
  - {name: drone_0, model: standard, attachment: [-0.5, 0.5]}
  - {name: drone_1, model: standard, attachment: [0.5, 0.5]}
bounds: {x: [-1.0, 7.5], y: [0.0, 4.5]}
variants:
  "1":
    description: >
      From resting left of the hill (x = 0.5) to resting right of it
      (x = 6.0). The straight line from start to goal crosses the hill, so
      pursuing the goal directly cannot succeed.
    start: [0.5, 0.5, 0.0]
    goal: [6.0, 0.5, 0.0]

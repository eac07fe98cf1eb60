# Report section 5.4, figure 4.12: slide the square across zones of
# different friction (blue mu 0.3, red mu 0.8, blue).
name: slide_square_on_rugged_surface
environment: rugged_surface
object: square
drones:
  - {name: drone_0, model: standard, attachment: [-0.5, 0.5]}
  - {name: drone_1, model: standard, attachment: [0.5, 0.5]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  "1":
    description: >
      From resting in the left blue zone (x = 0.5) across the red zone to
      resting in the right blue zone (x = 5.5). Free motion: the report's
      planner lifts the square (figure 5.7).
    start: [0.5, 0.5, 0.0]
    goal: [5.5, 0.5, 0.0]
  "1-on-surface":
    description: >
      Variant 1 with "separate" forbidden for environment contacts (section
      5.4.1): the square stays on the surface and cannot rotate, so it
      slides across the zones.
    start: [0.5, 0.5, 0.0]
    goal: [5.5, 0.5, 0.0]
    env_modes: [fixed, right-slide, left-slide]

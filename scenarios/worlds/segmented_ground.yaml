# The library's 1 m square slid by two drones along a ground made of 64
# abutting collinear segments: the same table as square_on_surface, cut
# into 0.15 m pieces.
#
# Environment: 64 blocks 0.15 m wide and 1 m deep from x = -1.6 to 8.0,
# their tops all at y = 0, mu_env 0.5 each (a floor of planks). Resting on
# it the square's bottom face spans 7 or 8 segments, so a resting pose has
# 8 or 9 environment contacts (the two corners and one at each segment
# joint under the face; coincident points of neighbours are merged by the
# contact detection) instead of the table's two; the mechanics are those of square_on_surface variant 1 (a straight
# slide needs the same forces), only the number of contacts and contact
# changes differs.
# Object and drones: the library's square (1 m, 1 kg, mu_obj 1) and two
# standard drones on its top corners, as in square_on_surface.
name: segmented_ground
environment:
  name: floor_of_64_planks
  shapes:
    - {name: seg_00, friction: 0.5, vertices: [[-1.6, -1.0], [-1.45, -1.0], [-1.45, 0.0], [-1.6, 0.0]]}
    - {name: seg_01, friction: 0.5, vertices: [[-1.45, -1.0], [-1.3, -1.0], [-1.3, 0.0], [-1.45, 0.0]]}
    - {name: seg_02, friction: 0.5, vertices: [[-1.3, -1.0], [-1.15, -1.0], [-1.15, 0.0], [-1.3, 0.0]]}
    - {name: seg_03, friction: 0.5, vertices: [[-1.15, -1.0], [-1.0, -1.0], [-1.0, 0.0], [-1.15, 0.0]]}
    - {name: seg_04, friction: 0.5, vertices: [[-1.0, -1.0], [-0.85, -1.0], [-0.85, 0.0], [-1.0, 0.0]]}
    - {name: seg_05, friction: 0.5, vertices: [[-0.85, -1.0], [-0.7, -1.0], [-0.7, 0.0], [-0.85, 0.0]]}
    - {name: seg_06, friction: 0.5, vertices: [[-0.7, -1.0], [-0.55, -1.0], [-0.55, 0.0], [-0.7, 0.0]]}
    - {name: seg_07, friction: 0.5, vertices: [[-0.55, -1.0], [-0.4, -1.0], [-0.4, 0.0], [-0.55, 0.0]]}
    - {name: seg_08, friction: 0.5, vertices: [[-0.4, -1.0], [-0.25, -1.0], [-0.25, 0.0], [-0.4, 0.0]]}
    - {name: seg_09, friction: 0.5, vertices: [[-0.25, -1.0], [-0.1, -1.0], [-0.1, 0.0], [-0.25, 0.0]]}
    - {name: seg_10, friction: 0.5, vertices: [[-0.1, -1.0], [0.05, -1.0], [0.05, 0.0], [-0.1, 0.0]]}
    - {name: seg_11, friction: 0.5, vertices: [[0.05, -1.0], [0.2, -1.0], [0.2, 0.0], [0.05, 0.0]]}
    - {name: seg_12, friction: 0.5, vertices: [[0.2, -1.0], [0.35, -1.0], [0.35, 0.0], [0.2, 0.0]]}
    - {name: seg_13, friction: 0.5, vertices: [[0.35, -1.0], [0.5, -1.0], [0.5, 0.0], [0.35, 0.0]]}
    - {name: seg_14, friction: 0.5, vertices: [[0.5, -1.0], [0.65, -1.0], [0.65, 0.0], [0.5, 0.0]]}
    - {name: seg_15, friction: 0.5, vertices: [[0.65, -1.0], [0.8, -1.0], [0.8, 0.0], [0.65, 0.0]]}
    - {name: seg_16, friction: 0.5, vertices: [[0.8, -1.0], [0.95, -1.0], [0.95, 0.0], [0.8, 0.0]]}
    - {name: seg_17, friction: 0.5, vertices: [[0.95, -1.0], [1.1, -1.0], [1.1, 0.0], [0.95, 0.0]]}
    - {name: seg_18, friction: 0.5, vertices: [[1.1, -1.0], [1.25, -1.0], [1.25, 0.0], [1.1, 0.0]]}
    - {name: seg_19, friction: 0.5, vertices: [[1.25, -1.0], [1.4, -1.0], [1.4, 0.0], [1.25, 0.0]]}
    - {name: seg_20, friction: 0.5, vertices: [[1.4, -1.0], [1.55, -1.0], [1.55, 0.0], [1.4, 0.0]]}
    - {name: seg_21, friction: 0.5, vertices: [[1.55, -1.0], [1.7, -1.0], [1.7, 0.0], [1.55, 0.0]]}
    - {name: seg_22, friction: 0.5, vertices: [[1.7, -1.0], [1.85, -1.0], [1.85, 0.0], [1.7, 0.0]]}
    - {name: seg_23, friction: 0.5, vertices: [[1.85, -1.0], [2.0, -1.0], [2.0, 0.0], [1.85, 0.0]]}
    - {name: seg_24, friction: 0.5, vertices: [[2.0, -1.0], [2.15, -1.0], [2.15, 0.0], [2.0, 0.0]]}
    - {name: seg_25, friction: 0.5, vertices: [[2.15, -1.0], [2.3, -1.0], [2.3, 0.0], [2.15, 0.0]]}
    - {name: seg_26, friction: 0.5, vertices: [[2.3, -1.0], [2.45, -1.0], [2.45, 0.0], [2.3, 0.0]]}
    - {name: seg_27, friction: 0.5, vertices: [[2.45, -1.0], [2.6, -1.0], [2.6, 0.0], [2.45, 0.0]]}
    - {name: seg_28, friction: 0.5, vertices: [[2.6, -1.0], [2.75, -1.0], [2.75, 0.0], [2.6, 0.0]]}
    - {name: seg_29, friction: 0.5, vertices: [[2.75, -1.0], [2.9, -1.0], [2.9, 0.0], [2.75, 0.0]]}
    - {name: seg_30, friction: 0.5, vertices: [[2.9, -1.0], [3.05, -1.0], [3.05, 0.0], [2.9, 0.0]]}
    - {name: seg_31, friction: 0.5, vertices: [[3.05, -1.0], [3.2, -1.0], [3.2, 0.0], [3.05, 0.0]]}
    - {name: seg_32, friction: 0.5, vertices: [[3.2, -1.0], [3.35, -1.0], [3.35, 0.0], [3.2, 0.0]]}
    - {name: seg_33, friction: 0.5, vertices: [[3.35, -1.0], [3.5, -1.0], [3.5, 0.0], [3.35, 0.0]]}
    - {name: seg_34, friction: 0.5, vertices: [[3.5, -1.0], [3.65, -1.0], [3.65, 0.0], [3.5, 0.0]]}
    - {name: seg_35, friction: 0.5, vertices: [[3.65, -1.0], [3.8, -1.0], [3.8, 0.0], [3.65, 0.0]]}
    - {name: seg_36, friction: 0.5, vertices: [[3.8, -1.0], [3.95, -1.0], [3.95, 0.0], [3.8, 0.0]]}
    - {name: seg_37, friction: 0.5, vertices: [[3.95, -1.0], [4.1, -1.0], [4.1, 0.0], [3.95, 0.0]]}
    - {name: seg_38, friction: 0.5, vertices: [[4.1, -1.0], [4.25, -1.0], [4.25, 0.0], [4.1, 0.0]]}
    - {name: seg_39, friction: 0.5, vertices: [[4.25, -1.0], [4.4, -1.0], [4.4, 0.0], [4.25, 0.0]]}
    - {name: seg_40, friction: 0.5, vertices: [[4.4, -1.0], [4.55, -1.0], [4.55, 0.0], [4.4, 0.0]]}
    - {name: seg_41, friction: 0.5, vertices: [[4.55, -1.0], [4.7, -1.0], [4.7, 0.0], [4.55, 0.0]]}
    - {name: seg_42, friction: 0.5, vertices: [[4.7, -1.0], [4.85, -1.0], [4.85, 0.0], [4.7, 0.0]]}
    - {name: seg_43, friction: 0.5, vertices: [[4.85, -1.0], [5.0, -1.0], [5.0, 0.0], [4.85, 0.0]]}
    - {name: seg_44, friction: 0.5, vertices: [[5.0, -1.0], [5.15, -1.0], [5.15, 0.0], [5.0, 0.0]]}
    - {name: seg_45, friction: 0.5, vertices: [[5.15, -1.0], [5.3, -1.0], [5.3, 0.0], [5.15, 0.0]]}
    - {name: seg_46, friction: 0.5, vertices: [[5.3, -1.0], [5.45, -1.0], [5.45, 0.0], [5.3, 0.0]]}
    - {name: seg_47, friction: 0.5, vertices: [[5.45, -1.0], [5.6, -1.0], [5.6, 0.0], [5.45, 0.0]]}
    - {name: seg_48, friction: 0.5, vertices: [[5.6, -1.0], [5.75, -1.0], [5.75, 0.0], [5.6, 0.0]]}
    - {name: seg_49, friction: 0.5, vertices: [[5.75, -1.0], [5.9, -1.0], [5.9, 0.0], [5.75, 0.0]]}
    - {name: seg_50, friction: 0.5, vertices: [[5.9, -1.0], [6.05, -1.0], [6.05, 0.0], [5.9, 0.0]]}
    - {name: seg_51, friction: 0.5, vertices: [[6.05, -1.0], [6.2, -1.0], [6.2, 0.0], [6.05, 0.0]]}
    - {name: seg_52, friction: 0.5, vertices: [[6.2, -1.0], [6.35, -1.0], [6.35, 0.0], [6.2, 0.0]]}
    - {name: seg_53, friction: 0.5, vertices: [[6.35, -1.0], [6.5, -1.0], [6.5, 0.0], [6.35, 0.0]]}
    - {name: seg_54, friction: 0.5, vertices: [[6.5, -1.0], [6.65, -1.0], [6.65, 0.0], [6.5, 0.0]]}
    - {name: seg_55, friction: 0.5, vertices: [[6.65, -1.0], [6.8, -1.0], [6.8, 0.0], [6.65, 0.0]]}
    - {name: seg_56, friction: 0.5, vertices: [[6.8, -1.0], [6.95, -1.0], [6.95, 0.0], [6.8, 0.0]]}
    - {name: seg_57, friction: 0.5, vertices: [[6.95, -1.0], [7.1, -1.0], [7.1, 0.0], [6.95, 0.0]]}
    - {name: seg_58, friction: 0.5, vertices: [[7.1, -1.0], [7.25, -1.0], [7.25, 0.0], [7.1, 0.0]]}
    - {name: seg_59, friction: 0.5, vertices: [[7.25, -1.0], [7.4, -1.0], [7.4, 0.0], [7.25, 0.0]]}
    - {name: seg_60, friction: 0.5, vertices: [[7.4, -1.0], [7.55, -1.0], [7.55, 0.0], [7.4, 0.0]]}
    - {name: seg_61, friction: 0.5, vertices: [[7.55, -1.0], [7.7, -1.0], [7.7, 0.0], [7.55, 0.0]]}
    - {name: seg_62, friction: 0.5, vertices: [[7.7, -1.0], [7.85, -1.0], [7.85, 0.0], [7.7, 0.0]]}
    - {name: seg_63, friction: 0.5, vertices: [[7.85, -1.0], [8.0, -1.0], [8.0, 0.0], [7.85, 0.0]]}
object: square
drones:
  - {name: drone_0, model: standard, attachment: [-0.5, 0.5]}
  - {name: drone_1, model: standard, attachment: [0.5, 0.5]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  slide:
    description: >
      Slide the square along the floor from x = 0.5 to x = 4.5 without
      leaving it (env_modes without separate, as slide_square_on_rugged_surface
      1-on-surface): it crosses about 27 segment joints.
    start: [0.5, 0.5, 0.0]
    goal: [4.5, 0.5, 0.0]
    env_modes: [fixed, right-slide, left-slide]
  free:
    description: >
      The same move with free motion (as square_on_surface variant 1): slid
      or lifted.
    start: [0.5, 0.5, 0.0]
    goal: [4.5, 0.5, 0.0]

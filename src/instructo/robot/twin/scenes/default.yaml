# The paper's pick-and-place scene: a Panda on a table with six bricks.
# SI units (m, rad, kg). World: robot base at the origin, x forward, y left, z up, table top z = 0.
name: default

table:
  size: [1.2, 1.4, 0.05]
  center_xy: [0.35, 0.0]
  rgba: [0.62, 0.52, 0.40, 1.0]

# Short bricks (4 x 4 x 5 cm) in the front row, tall bricks (4 x 4 x 10 cm) behind them.
# Pairs by row order: red-yellow, green-orange, blue-purple.
bricks:
  - {name: red,    color: red,    rgba: [0.85, 0.10, 0.10, 1.0], size: [0.04, 0.04, 0.05], position_xy: [0.55,  0.20]}
  - {name: green,  color: green,  rgba: [0.10, 0.70, 0.15, 1.0], size: [0.04, 0.04, 0.05], position_xy: [0.55,  0.00]}
  - {name: blue,   color: blue,   rgba: [0.10, 0.25, 0.90, 1.0], size: [0.04, 0.04, 0.05], position_xy: [0.55, -0.20]}
  - {name: yellow, color: yellow, rgba: [0.95, 0.85, 0.10, 1.0], size: [0.04, 0.04, 0.10], position_xy: [0.38,  0.20]}
  - {name: orange, color: orange, rgba: [0.95, 0.50, 0.05, 1.0], size: [0.04, 0.04, 0.10], position_xy: [0.38,  0.00]}
  - {name: purple, color: purple, rgba: [0.55, 0.15, 0.70, 1.0], size: [0.04, 0.04, 0.10], position_xy: [0.38, -0.20]}

# The AlignBrick demo: each tall brick 10 cm to the right (-y) of its short partner.
targets:
  yellow: [0.55,  0.10]
  orange: [0.55, -0.10]
  purple: [0.55, -0.30]

# The fixed workspace camera (the paper's static RealSense), in front of the robot looking back at it.
camera:
  position: [1.45, -0.60, 0.95]
  target: [0.28, 0.0, 0.24]
  width: 640
  height: 480
  fov_y: 0.7854

# Where the robot starts: suction tip 30 cm over the table, pointing straight down.
home_tip:
  translation: [0.45, 0.0, 0.30]
  orientation: [0.0, 0.0, 0.0, 1.0]

tool:
  tip_offset: 0.16
  rod_radius: 0.008
  cup_radius: 0.012
  cup_length: 0.02

grasp:
  distance_threshold: 0.002
  lock_time: 0.1
  release_time: 0.1

workspace:
  min: [-0.2, -0.7, 0.0]
  max: [0.9, 0.7, 0.9]

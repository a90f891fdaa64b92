# A parts-handling cell: a tray with six slots (a fixture), four pucks of different colours, a
# carrier made as a mesh (a fixture too), and a tall pillar beside the robot's reach to its left.
# SI units (m, degrees only in yaw_deg). World: robot base at the origin, x forward, y left, z up,
# table top z = 0. `instructo demo --scene tray` teaches PlacePuck here.
name: tray

table:
  size: [1.2, 1.4, 0.05]
  center_xy: [0.35, 0.0]
  rgba: [0.62, 0.52, 0.40, 1.0]

objects:
  - name: tray
    shape: box
    size: [0.30, 0.20, 0.02]
    fixed: true
    position_xy: [0.50, -0.15]
    yaw_deg: 0
    rgba: [0.35, 0.35, 0.38, 1.0]
    places:                          # on the tray's top face (its frame is at its centre)
      slot1: [-0.10, 0.05, 0.01]
      slot2: [0.00, 0.05, 0.01]
      slot3: [0.10, 0.05, 0.01]
      slot4: [-0.10, -0.05, 0.01]
      slot5: [0.00, -0.05, 0.01]
      slot6: [0.10, -0.05, 0.01]
  - {name: puck_red,    shape: cylinder, radius: 0.02, height: 0.03, color: red,    rgba: [0.85, 0.10, 0.10, 1.0], position_xy: [0.40, 0.20]}
  - {name: puck_blue,   shape: cylinder, radius: 0.02, height: 0.03, color: blue,   rgba: [0.10, 0.25, 0.90, 1.0], position_xy: [0.48, 0.20]}
  - {name: puck_green,  shape: cylinder, radius: 0.02, height: 0.03, color: green,  rgba: [0.10, 0.70, 0.15, 1.0], position_xy: [0.56, 0.20]}
  - {name: puck_yellow, shape: cylinder, radius: 0.02, height: 0.03, color: yellow, rgba: [0.95, 0.85, 0.10, 1.0], position_xy: [0.64, 0.20]}
  - name: carrier
    shape: mesh
    mesh: carrier.obj                # this folder's; in mm
    scale: 0.001
    fixed: true
    position_xy: [0.28, -0.15]
    rgba: [0.55, 0.15, 0.70, 1.0]
    affordances: [[0, 0, 0.031]]     # the top face's centre
  - name: pillar                     # where the forearm passes when the tool reaches far to the left
    shape: box
    size: [0.06, 0.06, 0.60]
    fixed: true
    position_xy: [0.0, 0.35]
    rgba: [0.30, 0.30, 0.32, 1.0]

# The PlacePuck demo: each puck to its slot.
targets:
  puck_red: tray.slot1
  puck_blue: tray.slot2
  puck_green: tray.slot3
  puck_yellow: tray.slot4

camera:
  position: [1.45, -0.60, 0.95]
  target: [0.28, 0.0, 0.24]
  width: 640
  height: 480
  fov_y: 0.7854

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

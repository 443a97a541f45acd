# A line drawn round a tumbler (the seed paper's 3D case study): a cylinder 80 mm across and
# 110 mm tall (tumbler.stl, made by scripts/make-example-parts.sh) standing 450 mm in front of a
# UR5; a geodesic through three picks round the side that faces the robot, 55 mm up.
#   urcam plan examples/tumbler/job.yaml -o build/example/tumbler
robot:
  model: ur5
tool:
  tcp: [0, 0, 100 mm, 0, 0, 0]       # pen tip 100 mm in front of the flange
part:
  mesh: tumbler.stl
  units: mm
  pose: [0, -450 mm, 0, 0, 0, 0]     # on the table in front of the robot
path:
  source: surface
  method: geodesic                   # on a cylinder: a helix, here a horizontal arc
  picks:                             # part frame, mm
    - [34.641 mm, 20 mm, 55 mm]      # 30 deg
    - [0, 40 mm, 55 mm]              # 90 deg: facing the robot
    - [-34.641 mm, 20 mm, 55 mm]     # 150 deg
  step: 2 mm
process:
  speed: 30 mm/s
  approach: 15 mm
  retract: 15 mm
  io: standard
planner:
  free_z: 180 deg                    # a pen is round

# A line drawn round a tumbler (the seed paper's 3D case study): a cylinder 80 mm across and
# 110 mm tall (tumbler.stl, made by scripts/make-example-parts.sh) standing 450 mm in front of a
# UR5; a geodesic through three picks round the side that faces the robot, 55 mm up.
# The arc spans 60 deg, 60..120 deg round the axis (90 deg faces the robot). Wider arcs meet
# the wrist singularity (q5 = 0, axis 6 parallel to axes 2-4): with the pen horizontal, pointing
# along z into the wall at angle A, it is singular where z . tip = 450 mm * sin(A) - 40 mm equals
# d4 + d6 + pen = 109.15 + 82.3 + 100 = 291.5 mm, at A = 47.4 and 132.6 deg; each IK branch
# meets one of them whatever the rotation about the pen (free_z moves only q6), so a 30..150 deg
# arc crosses it (|sin q5| 1.4e-4 at a waypoint with 455 waypoints). 60..120 deg keeps
# |sin q5| >= 0.18, approach and retract included.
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
    - [20 mm, 34.641 mm, 55 mm]      # 60 deg
    - [0, 40 mm, 55 mm]              # 90 deg: facing the robot
    - [-20 mm, 34.641 mm, 55 mm]     # 120 deg
  step: 2 mm
process:
  speed: 30 mm/s
  approach: 15 mm
  retract: 15 mm
  io: standard
planner:
  free_z: 180 deg                    # a pen is round

# Drawing job: the horse silhouette (CC0, examples/data/README.md) drawn with a pen by a UR5 on
# a vertical 200 mm x 200 mm board, placed as in the seed paper (Table 1: image Y -> Base X,
# image X -> Base Z; the paper's board is at Base Y = -300 mm).
#   urcam plan examples/drawing/job.yaml -o build/example/drawing
#
# The board is at Base y = -400 mm, not the paper's -300 mm: with the pen (100 mm) horizontal
# and pointing along -y, the UR5's wrist is singular (q5 = 0) where the pen tip is at
# y = -(d4 + d6 + 100 mm) = -291.5 mm, so on a board at -300 mm every 10 mm approach and retract
# move crosses the singular plane, where a linear move makes joints 4 and 6 spin (urcam solve
# rejects a path whose sin q5 changes sign between waypoints). At -400 mm |sin q5| >= 0.46.
robot:
  model: ur5
tool:
  tcp: [0, 0, 100 mm, 0, 0, 0]   # pen tip 100 mm in front of the flange
path:
  source: image
  image: ../data/horse.png
  width: 200 mm
  height: 200 mm
  plane: paper                   # the paper's vertical board
  board_y: -400 mm               # 100 mm further than the paper's -300 mm: see below
  max_waypoints: 455             # as many waypoints as the paper's example
process:
  speed: 50 mm/s                 # pen speed on the board
  approach: 10 mm                # lift between strokes, along the pen axis
  io: standard                   # pen actuator on standard digital output 0
  io_index: 0
planner:
  free_z: 180 deg                # a pen is round: any rotation about its axis
output:
  layout: program

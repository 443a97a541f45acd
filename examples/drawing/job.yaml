# Drawing job: the horse silhouette (CC0, examples/data/README.md) drawn with a pen by a UR5 on
# a vertical 200 mm x 200 mm board, placed as in the seed paper (Table 1: image Y -> Base X,
# image X -> Base Z, the board at Base Y = -300 mm).
#   urcam plan examples/drawing/job.yaml -o build/example/drawing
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
  board_y: -300 mm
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

# A glue bead round a panel at constant speed, the dispenser on tool digital output 0: a closed
# loop 10 mm inside the edge of the top face of a 300 x 200 x 12 mm panel (panel.stl, made by
# scripts/make-example-parts.sh) lying on the table in front of a UR5.
#   urcam plan examples/glue_bead/job.yaml -o build/example/glue_bead
robot:
  model: ur5
tool:
  tcp: [0, 0, 120 mm, 0, 0, 0]      # nozzle tip 120 mm in front of the flange
part:
  mesh: panel.stl
  pose: [0, -450 mm, 0, 0, 0, 0]
path:
  source: surface
  picks:                            # the four corners of the bead, part frame
    - [-140 mm, -90 mm, 12 mm]
    - [140 mm, -90 mm, 12 mm]
    - [140 mm, 90 mm, 12 mm]
    - [-140 mm, 90 mm, 12 mm]
  closed: true                      # back to the first corner
  step: 2 mm
process:
  speed: 20 mm/s                    # bead speed; the report lists where corners slow it
  standoff: 2 mm                    # nozzle 2 mm above the surface
  approach: 20 mm
  retract: 20 mm
  io: tool                          # dispenser valve on the tool connector
  io_index: 0
planner:
  free_z: 180 deg                   # a round nozzle

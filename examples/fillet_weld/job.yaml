# A fillet weld at the foot of a tube standing on a plate: plate 250 x 250 x 10 mm with a tube
# 50 mm across and 150 mm tall on its centre (plate_tube.stl, made by
# scripts/make-example-parts.sh), in front of a UR5. The torch follows the half of the seam that
# faces the robot, halfway between tube and plate (45 deg to both), with the tube, the plate and
# the arm checked for collisions.
#   urcam plan examples/fillet_weld/job.yaml -o build/example/fillet_weld
robot:
  model: ur5
tool:
  tcp: [0, 0, 180 mm, 0, 0, 0]        # straight torch, wire tip 180 mm from the flange
  geometry: cone:20 mm,6 mm,160 mm    # torch body tapering to the nozzle, 20 mm short of the tip
  tip_allowance: 0
part:
  mesh: plate_tube.stl
  pose: [0, -450 mm, 0, 0, 0, 0]
path:
  source: surface
  method: seam                        # along the tube's foot, where tube and plate touch;
                                      # tool Z bisects the wall and the plate (45 deg to both)
  picks:                              # near the foot (snapped onto the seam), part frame
    - [25 mm, 0, 1 mm]                # 0 deg
    - [0, 25 mm, 1 mm]                # 90 deg: facing the robot
    - [-25 mm, 0, 1 mm]               # 180 deg
  step: 2 mm
process:
  speed: 8 mm/s                       # welding speed along the seam
  approach: 20 mm
  retract: 20 mm
  io: standard                        # arc on/off on standard digital output 1
  io_index: 1
planner:
  free_z: 180 deg                     # round torch nozzle
  collision_margin: 5 mm

#!/usr/bin/env bash
# Writes the example parts (ASCII STL, millimetres, Z up) that examples/*/job.yaml use. They are
# generated, not third-party files, and committed so that the examples run without this script;
# run it again after changing a size here. Deterministic (awk with fixed formatting).
#   scripts/make-example-parts.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# stl NAME < "x1 y1 z1 x2 y2 z2 x3 y3 z3" lines (counter-clockwise seen from outside).
stl() {
  awk -v name="$1" 'BEGIN { printf "solid %s\n", name }
  {
    ux = $4 - $1; uy = $5 - $2; uz = $6 - $3; vx = $7 - $1; vy = $8 - $2; vz = $9 - $3
    nx = uy * vz - uz * vy; ny = uz * vx - ux * vz; nz = ux * vy - uy * vx
    l = sqrt(nx * nx + ny * ny + nz * nz); if (l > 0) { nx /= l; ny /= l; nz /= l }
    printf "  facet normal %.6f %.6f %.6f\n    outer loop\n", nx, ny, nz
    for (i = 1; i <= 9; i += 3) printf "      vertex %.6f %.6f %.6f\n", $i, $(i + 1), $(i + 2)
    printf "    endloop\n  endfacet\n"
  }
  END { printf "endsolid %s\n", name }'
}

# cylinder CX CY Z0 R H N: closed cylinder on the Z axis through (CX, CY), from Z0 to Z0 + H.
cylinder() {
  awk -v cx="$1" -v cy="$2" -v z0="$3" -v r="$4" -v h="$5" -v n="$6" 'BEGIN {
    pi = atan2(0, -1); z1 = z0 + h
    for (i = 0; i < n; i++) {
      a = 2 * pi * i / n; b = 2 * pi * (i + 1) / n
      x0 = cx + r * cos(a); y0 = cy + r * sin(a); x1 = cx + r * cos(b); y1 = cy + r * sin(b)
      print x0, y0, z0, x1, y1, z0, x1, y1, z1
      print x0, y0, z0, x1, y1, z1, x0, y0, z1
      print cx, cy, z1, x0, y0, z1, x1, y1, z1
      print cx, cy, z0, x1, y1, z0, x0, y0, z0
    }
  }'
}

# box X0 Y0 Z0 X1 Y1 Z1: closed axis-aligned box.
box() {
  awk -v a="$1" -v b="$2" -v c="$3" -v d="$4" -v e="$5" -v f="$6" 'BEGIN {
    print a, b, c, d, e, c, d, b, c;  print a, b, c, a, e, c, d, e, c   # bottom (-z)
    print a, b, f, d, b, f, d, e, f;  print a, b, f, d, e, f, a, e, f   # top (+z)
    print a, b, c, d, b, c, d, b, f;  print a, b, c, d, b, f, a, b, f   # front (-y)
    print a, e, c, a, e, f, d, e, f;  print a, e, c, d, e, f, d, e, c   # back (+y)
    print a, b, c, a, b, f, a, e, f;  print a, b, c, a, e, f, a, e, c   # left (-x)
    print d, b, c, d, e, c, d, e, f;  print d, b, c, d, e, f, d, b, f   # right (+x)
  }'
}

# A tumbler: 80 mm diameter, 110 mm tall, 128 facets round.
cylinder 0 0 0 40 110 128 | stl tumbler > examples/tumbler/tumbler.stl
# A panel 300 x 200 x 12 mm.
box -150 -100 0 150 100 12 | stl panel > examples/glue_bead/panel.stl
# A 250 x 250 x 10 mm plate with a 50 mm tube, 150 mm tall, standing on its centre.
{ box -125 -125 -10 125 125 0; cylinder 0 0 0 25 150 96; } | stl plate_tube \
  > examples/fillet_weld/plate_tube.stl
echo "wrote examples/tumbler/tumbler.stl examples/glue_bead/panel.stl examples/fillet_weld/plate_tube.stl"

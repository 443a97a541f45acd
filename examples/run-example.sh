#!/usr/bin/env bash
# Example jobs: the drawing job of examples/drawing/job.yaml through the whole pipeline
# (`urcam plan`), then the same stages one command at a time; plus FK / IK on the UR5.
set -euo pipefail
cd "$(dirname "$0")/.."
urcam=${URCAM_BIN:-build/tools/urcam}
out=${URCAM_EXAMPLE_OUT:-build/example}
mkdir -p "$out"

run() {
  echo "\$ urcam $*"
  "$urcam" "$@"
}

# 0. The whole pipeline from one job file: the horse drawn with a pen on the seed paper's
#    vertical board (trajectory.csv, program.script, report.json, path-preview.png).
run plan examples/drawing/job.yaml -o "$out/drawing"

# 1. Path source: the horse silhouette, Otsu + contours, fitted into 200 x 200 mm on the
#    default table plane, with a preview of the path over the image.
run image examples/data/horse.png -o "$out/horse.csv" --preview "$out/horse-preview.png" \
  --max-waypoints 455
# 2. Output: a URScript program (movel at 0.05 m/s, proven blend radii, pen on standard
#    digital output 0).
run script "$out/horse.csv" -o "$out/horse.script" --process-output standard:0 --speed 0.05
# 3. The checker replays the program and compares every target with the CSV.
run check "$out/horse.script" --against "$out/horse.csv" --robot ur5

# Kinematics: the TCP pose of a configuration and every IK solution back.
q="0.3,-1.2,1.4,-1.8,-1.5708,0.6"
run fk --robot ur5 --joints "$q"
pose=$("$urcam" fk --robot ur5 --joints "$q" | sed -e 's/^p\[//' -e 's/\]$//' -e 's/ //g')
run ik --robot ur5 --pose "$pose" --near "$q"
echo "outputs in $out/"

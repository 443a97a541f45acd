#!/usr/bin/env bash
# Writes docs/cli.md from the built urcam's own --help texts, so the reference cannot drift (a
# ctest compares). Usage: scripts/generate-cli-reference.sh [URCAM_BIN] > docs/cli.md
set -euo pipefail
urcam=${1:-build/tools/urcam}
cat <<'HEAD'
# Command-line reference

Generated from `urcam COMMAND --help` by `scripts/generate-cli-reference.sh`; a test fails when
it differs from the built program. Numbers are SI unless a unit follows them (`150mm`, `10deg`,
`50mm/s`). The job file of `urcam plan` is in [job-file.md](job-file.md), the CSV layout in
[csv.md](csv.md), URScript output and checking in [urscript.md](urscript.md).
HEAD
for cmd in plan image mesh-info surface solve collide retime script check view pick bench fk ik robots; do
  printf '\n## urcam %s\n\n```\n' "$cmd"
  "$urcam" "$cmd" --help
  printf '```\n'
done

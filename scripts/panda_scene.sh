#!/usr/bin/env bash
# Writes issue 19's public-arm scene: the Franka panda of PyPI's example-robot-data over a
# 1 200 × 800 mm table with a 200 × 300 × 320 mm block on it, three axes (panda_joint1
# −165…165°, panda_joint2 −100…100°, panda_joint4 −175…−5°), panda_joint6 held at 90°,
# δ = d_m = 10 mm; one scene file per grid step.
#
#   scripts/panda_scene.sh CORPUS OUT_DIR [STEP_DEG ...]     (default steps: 5 2.5 1)
#
# CORPUS is the example-robot-data robots folder (as CONFMAP_URDF_CORPUS; .ci/run shows how to
# fetch it: `pip download --no-deps example-robot-data`, then unzip the wheel). Writes
# OUT_DIR/table.obj, OUT_DIR/block.obj and OUT_DIR/panda_STEP.toml, for example
# `confmap bench --scene OUT_DIR/panda_2.5.toml --runs 1 --reference-samples 5 --growth 2.5,1`.
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 CORPUS OUT_DIR [STEP_DEG ...]" >&2
  exit 2
fi
corpus="$(cd "$1" && pwd)"
out="$2"
shift 2
steps=("$@")
[ ${#steps[@]} -gt 0 ] || steps=(5 2.5 1)
urdf="$corpus/panda_description/urdf/panda.urdf"
if [ ! -f "$urdf" ]; then
  echo "$0: $urdf: no panda in this corpus" >&2
  exit 2
fi
# package://example-robot-data/… resolves to the folder above the robots folder when that is
# the package (the wheel's layout), else to CORPUS/example-robot-data.
if [ "$(basename "$(dirname "$corpus")")" = "example-robot-data" ]; then
  pkg="$(dirname "$corpus")"
else
  pkg="$corpus/example-robot-data"
fi
mkdir -p "$out"

# An axis-aligned box [x0,x1] × [y0,y1] × [z0,z1] (mm, scene frame: y up) as an OBJ.
box_obj() {
  local x0=$1 x1=$2 y0=$3 y1=$4 z0=$5 z1=$6
  cat <<EOF
v $x0 $y0 $z0
v $x1 $y0 $z0
v $x0 $y1 $z0
v $x1 $y1 $z0
v $x0 $y0 $z1
v $x1 $y0 $z1
v $x0 $y1 $z1
v $x1 $y1 $z1
f 1 3 2
f 2 3 4
f 5 6 7
f 6 8 7
f 1 2 5
f 2 6 5
f 3 7 4
f 4 7 8
f 1 5 3
f 3 5 7
f 2 4 6
f 4 8 6
EOF
}
# The table top (40 mm thick) just below the arm's base, which stands on it; the block on the
# table 500 mm in front of the base.
box_obj -600 600 -41 -1 -400 400 >"$out/table.obj"
box_obj 400 600 -1 319 -150 150 >"$out/block.obj"

for s in "${steps[@]}"; do
  cat >"$out/panda_$s.toml" <<EOF
name = "panda-table-$s"
safe_distance = 10.0
point_spacing = 10.0

[packages]
example-robot-data = "$pkg"

[[body]]
name = "table"
joint = "world"
mesh = "table.obj"

[[body]]
name = "block"
joint = "world"
mesh = "block.obj"

[[robot]]
name = "panda"
urdf = "$urdf"
base_rpy = [-90.0, 0.0, 0.0]     # URDF z up → scene y up

[[robot.axis]]
joint = "panda_joint1"
min = -165.0
max = 165.0
step = $s

[[robot.axis]]
joint = "panda_joint2"
min = -100.0
max = 100.0
step = $s

[[robot.axis]]
joint = "panda_joint4"
min = -175.0
max = -5.0
step = $s

[robot.hold]
panda_joint6 = 90.0
EOF
done
echo "wrote $out/panda_{$(IFS=,; echo "${steps[*]}")}.toml" >&2

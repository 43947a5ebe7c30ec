#!/usr/bin/env bash
# docs/planner.md "Exact 6-D plans": exact `plan --method full` on the 6-D triple-turret file
# against the aligned chain (rct and full blocks) on the pair files, on the same random free
# pairs. Needs /tmp/sh/w5.cspace (build meshes/triple_turret/scene_6d.toml), the pair files
# /tmp/sh/tt-pair12.cspace, /tmp/sh/tt-pair23.cspace (build meshes/triple_turret/scene.toml
# -o /tmp/sh/tt.cspace) and /tmp/sh/pairs.txt (scripts/random_free_pairs.py
# /tmp/sh/w5.cspace 20 1 > /tmp/sh/pairs.txt).
B=${CONFMAP:-target/release/confmap}
while read s t; do
  full=$( { /usr/bin/time -f "RSS %M" $B plan /tmp/sh/w5.cspace --start $s --target $t --method full --json -o /tmp/sh/full.csv 2>/tmp/sh/err.txt; } 2>&1 )
  rss=$(grep -o "RSS [0-9]*" /tmp/sh/err.txt)
  fj=$(echo "$full" | python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["found"], d["grid_steps"], "%.3f"%d["seconds"])' 2>/dev/null)
  cj=$($B plan /tmp/sh/tt-pair12.cspace,/tmp/sh/tt-pair23.cspace --start $s --target $t --method rct --json 2>/dev/null | python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["found"], d["grid_steps"], "%.4f"%d["seconds"])' 2>/dev/null)
  cf=$($B plan /tmp/sh/tt-pair12.cspace,/tmp/sh/tt-pair23.cspace --start $s --target $t --method full --json 2>/dev/null | python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["found"], d["grid_steps"], "%.4f"%d["seconds"])' 2>/dev/null)
  echo "$s $t | full6d $fj $rss | chain_rct ${cj:-none} | chain_full ${cf:-none}"
done < /tmp/sh/pairs.txt

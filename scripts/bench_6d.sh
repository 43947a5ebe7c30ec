#!/usr/bin/env bash
# docs/planner.md "Exact 6-D plans": `plan --method full` on the 6-D triple-turret file, one
# fresh process per query (file read and planner setup included: what a user of `plan` pays),
# on the pairs of $DIR/pairs.txt. Give several binaries to interleave them query by query (a
# before/after comparison on a loaded machine). Prints per query and a summary per binary:
# wall seconds, CPU seconds (user + sys), peak RSS, moves.
#   DIR=/tmp/sh; confmap build meshes/triple_turret/scene_6d.toml -o $DIR/w5.cspace
#   scripts/random_free_pairs.py $DIR/w5.cspace 20 1 > $DIR/pairs.txt
#   DIR=$DIR scripts/bench_6d.sh [BINARY…]      (default target/release/confmap)
# The chain comparison on the same kind of pairs: confmap stats $DIR/w5.cspace --chain …
set -eu
DIR=${DIR:-/tmp/sh}
[ $# -gt 0 ] || set -- target/release/confmap
log=$(mktemp)
while read -r s t; do
  for b in "$@"; do
    /usr/bin/time -f "%e %U %S %M" -o "$DIR/time.txt" "$b" plan "$DIR/w5.cspace" --start "$s" \
      --target "$t" --method full --json > "$DIR/out.json" 2>/dev/null || true
    steps=$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["grid_steps"] if d["found"] else "none")' "$DIR/out.json")
    read -r wall user sys rss < "$DIR/time.txt"
    echo "$b $s $t steps $steps wall $wall cpu $(awk "BEGIN{print $user + $sys}") rss_mib $((rss / 1024))" | tee -a "$log"
  done
done < "$DIR/pairs.txt"
python3 - "$log" <<'PY'
import statistics as S, sys
rows = {}
for l in open(sys.argv[1]):
    f = l.split(); rows.setdefault(f[0], []).append((float(f[6]), float(f[8]), int(f[10]), f[4]))
for b, r in rows.items():
    w = [x[0] for x in r]; c = [x[1] for x in r]; m = [x[2] for x in r]
    print(f"{b}: {len(r)} queries, wall mean {S.mean(w):.2f} s (median {S.median(w):.2f}, max {max(w):.2f}), "
          f"cpu mean {S.mean(c):.2f} s, peak RSS max {max(m)} MiB (median {S.median(m):.0f})")
PY
rm -f "$log"

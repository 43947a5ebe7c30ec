#!/usr/bin/env bash
# Speed of `confmap verify` on the default scene (README "Verification" figures):
# configurations/s at --samples 2000 and the path check of the rct-fast case-study path
# (187 moves at 2°). Wall seconds from the JSON, CPU seconds from /usr/bin/time.
set -euo pipefail
cd "$(dirname "$0")/.."
B=target/release/confmap
S=meshes/double_turret/scene.toml
D=$(mktemp -d)
$B build "$S" --backend cpu -o "$D/dt2.cspace" >/dev/null 2>&1
$B plan "$D/dt2.cspace" --start 40,-10,160,16 --target 264,0,10,-10 --method rct --converge fast \
  --speed 2 -o "$D/fast.csv" >/dev/null 2>&1
echo "moves: $(( $(wc -l < "$D/fast.csv") - 2 ))"
for seed in 1 2 3 4 5; do
  /usr/bin/time -f "cpu %U+%S s" $B verify "$S" "$D/dt2.cspace" --samples 2000 --seed "$seed" --json 2>"$D/t" \
    | python3 -c 'import json,sys; j=json.load(sys.stdin); print("configs", j["samples"], "violations", j["violations"], "seconds %.3f" % j["seconds"], "configs/s %.0f" % (j["samples"]/j["seconds"]), end=" ")'
  tail -1 "$D/t"
done
/usr/bin/time -f "baseline (--samples 1) cpu %U+%S s" $B verify "$S" "$D/dt2.cspace" --samples 1 --json >/dev/null
for k in 1 2 3 4 5; do
  /usr/bin/time -f "cpu %U+%S s" $B verify "$S" --path "$D/fast.csv" --json 2>"$D/t" \
    | python3 -c 'import json,sys; j=json.load(sys.stdin); print("path moves", j["moves"], "min %.4f mm" % j["min_clearance_mm"], "queries", j["queries"], "seconds %.3f" % j["seconds"], end=" ")'
  tail -1 "$D/t"
done
rm -rf "$D"

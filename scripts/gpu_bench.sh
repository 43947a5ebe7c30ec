#!/usr/bin/env bash
# GPU benchmark for a machine with a real GPU (e.g. an NVIDIA H100). Not run by CI.
#
# Needs: the repository, a Rust toolchain, cargo's registry already fetched (it builds
# with --offline), the NVIDIA driver with its Vulkan ICD (libnvidia-gl / nvidia_icd.json).
# Prints one JSON object on stdout: the adapter and, per scene, gpu and cpu seconds and
# configurations/s measured in the same run (gpu::bench::run), plus the W1 build reports.
# Targets (issue 10): W1 occupancy (meshes/double_turret/scene.toml, 42 M configurations)
# <= 20 ms on an H100, kernels only and end to end; with --clearance <= 200 ms.
set -euo pipefail
cd "$(dirname "$0")/.."
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  XDG_RUNTIME_DIR="$(mktemp -d)"; chmod 700 "$XDG_RUNTIME_DIR"; export XDG_RUNTIME_DIR
fi
cargo build --release --offline --tests >&2
bin=target/release/confmap
out="$(mktemp -d)"
# W1 with the real binary: once to warm caches, then three timed runs each.
"$bin" build --backend gpu -o "$out/w1.cspace" --json >/dev/null
runs=""
for i in 1 2 3; do
  g="$(CONFMAP_TRACE=1 "$bin" build --backend gpu -o "$out/w1.cspace" --json 2>>"$out/trace.txt")"
  c="$("$bin" build --backend cpu -o "$out/w1_cpu.cspace" --json 2>/dev/null)"
  runs="${runs}${runs:+,}{\"gpu\":$g,\"cpu\":$c}"
done
# W1 with clearance, once each (the clearance target).
clr="{\"gpu\":$("$bin" build --backend gpu --clearance -o "$out/w1c.cspace" --json 2>>"$out/trace.txt"),\"cpu\":$("$bin" build --backend cpu --clearance -o "$out/w1c_cpu.cspace" --json 2>/dev/null)}"
# gpu::bench::run: 5° scene and W1, gpu vs cpu in one process, per-stage seconds (`stages`:
# kernels and their read-backs) and the bits compared.
bench="$(cargo test --release --offline --test gpu_bench -- --ignored --nocapture --test-threads 1 2>/dev/null \
  | sed -n '/^{/,/^}/p')"
echo "{\"w1_runs\":[${runs}],\"w1_clearance\":${clr},\"bench\":${bench:-null}}"
echo "per-stage trace: $out/trace.txt" >&2

#!/usr/bin/env bash
# The flight program against the toolkit program on the same flight, in one run: binary size,
# what each asks the dynamic linker for, start-up (`--version`, median of 5) and, on one
# simulated flyover, wall time, CPU seconds per flight second and peak RSS (GNU time), with
# the two event files compared line by line.
# Usage: bench/compare_onboard.sh MODEL FLIGHT_DIR (simulate-flight's output: array.wav, poses.csv)
set -euo pipefail
model="$1"; flight="$2"
root="$(cd "$(dirname "$0")/.." && pwd)"
skyear="${SKYEAR:-$root/build/bin/skyear}"
onboard="${ONBOARD:-$root/build/bin/skyear-onboard}"
array="$root/configs/arrays/circular7.yaml"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
median_startup() {
  for _ in 1 2 3 4 5; do /usr/bin/time -f "%e" "$@" --version 2>&1 >/dev/null | tail -1; done | sort -n | sed -n 3p
}
echo "| | skyear-onboard | skyear |"
echo "| --- | --- | --- |"
echo "| size | $(du -k "$onboard" | cut -f1) KiB | $(du -k "$skyear" | cut -f1) KiB |"
needed() { readelf -d "$1" | sed -n 's/.*Shared library: \[\(.*\)\]/\1/p' | tr '\n' ' '; }
echo "| NEEDED | $(needed "$onboard") | $(needed "$skyear") |"
echo "| start-up (--version, median of 5) | $(median_startup "$onboard") s | $(median_startup "$skyear") s |"
/usr/bin/time -f "%e %M" -o "$tmp/onboard.time" "$onboard" --log-level warn --threads 1 --model "$model" --array "$array" \
  --config "$root/configs/onboard.yaml" --input "$flight/array.wav" --poses "$flight/poses.csv" --events "$tmp/onboard.jsonl" >/dev/null
/usr/bin/time -f "%e %M" -o "$tmp/run.time" "$skyear" --log-level warn --threads 1 run --model "$model" --array "$array" \
  --config "$root/configs/default.yaml" --input "$flight/array.wav" --poses "$flight/poses.csv" --no-always-on \
  --out "$tmp/run.jsonl" >/dev/null
/usr/bin/python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
def read(name):
    lines = open(f"{tmp}/{name}.jsonl").read().splitlines()
    wall, rss_kib = open(f"{tmp}/{name}.time").read().split()
    return [l for l in lines if '"type":"summary"' not in l], json.loads(lines[-1]), float(wall), int(rss_kib) / 1024
a, sa, wa, ra = read("onboard")
b, sb, wb, rb = read("run")
print(f"| flight ({sa['audio_seconds']:.1f} s, 7 ch at 48 kHz): wall | {wa:.1f} s | {wb:.1f} s |")
print(f"| CPU s per flight s (whole process / Sentinel) | {sa['cpu_s_per_flight_s']['process']:.4f} / {sa['cpu_s_per_flight_s']['sentinel']:.4f} "
      f"| - / {sb['cpu_s_per_flight_s']['sentinel']:.4f} |")
print(f"| peak RSS | {ra:.0f} MiB | {rb:.0f} MiB |")
print(f"| events | {len(a)} | {len(b)} (identical: {a == b}) |")
PY

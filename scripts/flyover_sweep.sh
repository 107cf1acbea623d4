#!/usr/bin/env bash
# The simulated flyover over a grid of hover spacings and seeds: simulate-flight, run and
# evaluate-flight for each, then one table of triggers, usable DoAs, DoA error and final
# localisation error. The spacing is the one thing the paper leaves open about its flyover;
# this measures how the result depends on it instead of picking one.
# Environment: MANIFEST (the corpus; default the dev corpus), SKYEAR (the program; default build/bin/skyear).
# Usage: scripts/flyover_sweep.sh MODEL FLIGHT_CONFIG OUT_DIR "SPACINGS" "SEEDS" [run options...]
#   e.g. scripts/flyover_sweep.sh models/desert_small_rho0.1.pt configs/flights/desert.yaml \
#        runs/flyover_sweep_desert "10 5 2.5" "0 1 2"
#   A spacing of "-" keeps the flight's own (the continuous flights have none):
#        scripts/flyover_sweep.sh models/desert_small_rho0.1.pt configs/flights/desert_continuous.yaml \
#        runs/continuous_desert - "0 1 2 3 4"
set -euo pipefail
model="$1"; flight="$2"; out="$3"; spacings="$4"; seeds="$5"; shift 5
root="$(cd "$(dirname "$0")/.." && pwd)"
skyear="${SKYEAR:-$root/build/bin/skyear}"  # SKYEAR: another build of the program
manifest="${MANIFEST:-$root/../shared/data/dev/manifest.csv}"
array=$(/usr/bin/python3 -c "import sys,yaml,os; c=yaml.safe_load(open(sys.argv[1])); print(os.path.normpath(os.path.join(os.path.dirname(sys.argv[1]), c['array'])))" "$flight")
mkdir -p "$out"
for spacing in $spacings; do
  for seed in $seeds; do
    dir="$out/spacing${spacing}_seed${seed}"
    if [ ! -f "$dir/eval/summary.json" ]; then
      spacing_set=(); [ "$spacing" = "-" ] || spacing_set=(--set "trajectory.spacing_m=$spacing")
      "$skyear" --log-level warn simulate-flight --config "$flight" "${spacing_set[@]}" --seed "$seed" \
        --manifest "$manifest" --out "$dir" > "$dir.simulate.log" 2>&1 || { cat "$dir.simulate.log"; exit 1; }
      "$skyear" --threads 1 --log-level warn run --model "$model" --array "$array" --config "$root/configs/default.yaml" \
        --input "$dir/array.wav" --poses "$dir/poses.csv" --out "$dir/events.jsonl" --no-always-on "$@" > "$dir.run.log" 2>&1 \
        || { cat "$dir.run.log"; exit 1; }
      "$skyear" --log-level warn evaluate-flight --events "$dir/events.jsonl" --truth "$dir/truth.json" --out "$dir/eval" \
        > "$dir.eval.log" 2>&1 || { cat "$dir.eval.log"; exit 1; }
      rm -f "$dir/array.wav"  # 0.2-0.5 GB each; rerun the simulation (same seed) to get it back
    fi
  done
done
/usr/bin/python3 - "$out" "$model" "$flight" "$spacings" "$seeds" "$*" <<'PY'
import json, sys, statistics as st
out, model, flight, spacings, seeds, extra = sys.argv[1:7]
print(f"flyover sweep: model {model}, flight {flight}, dev corpus, default search options{(' + ' + extra) if extra else ''}")
print("| spacing (m) | seed | observations | triggers (true) | DoAs | usable | refused (sky-side) | median DoA error of the rays used (deg) | final error (m) |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
rows = []
for s in spacings.split():
    for seed in seeds.split():
        j = json.load(open(f"{out}/spacing{s}_seed{seed}/eval/summary.json"))
        f = j["final_error_m"]; d = j.get("median_used_doa_error_deg", j["median_usable_doa_error_deg"])
        rows.append((s, f))
        print(f"| {s} | {seed} | {j['observations']} | {j['triggers']} ({j['true_triggers']}) | {j['doas']} | {j['usable_doas']} | {j.get('refused_doas', 0)} | "
              f"{'-' if d is None else f'{d:.1f}'} | {'no fix' if f is None else f'{f:.2f}'} |")
for s in spacings.split():
    fs = [f for t, f in rows if t == s]
    fixed = [f for f in fs if f is not None]
    print(f"spacing {s} m: fix in {len(fixed)}/{len(fs)} flights" + (f", median final error {st.median(fixed):.2f} m" if fixed else ""))
PY

#!/usr/bin/env bash
# Localisation peers on the same simulated flights (issue 19, item 5): for each continuous
# flight and seed, (a) the toolkit's default chain (`skyear run`: Sentinel-gated Responder,
# sky-side test, hypotheses of consistent rays, angular weights), (b) a plain GCC-PHAT +
# least-squares baseline (`skyear run` with PHAT, a 1 s window, one least squares over every
# usable ray, no sky-side test), (c) ODAS (introlab/odas, always on: no Sentinel) on the same
# recording with a config made from the same array file (bench/odas_config.py), its tracked
# sources (SST) and, separately, its strongest potential source per frame (SSL) triangulated by
# the toolkit's localiser (`skyear localize`, default options). Every peer is scored by
# `skyear evaluate-flight`; one markdown table: usable rays, median DoA error of the rays used
# (all, and from within NEAR_M of the victim), final error, CPU s per flight s.
#
# Usage: bench/compare_localisation.sh OUT_DIR [SEEDS] [FLIGHTS]
#   SEEDS default "0 1 2 3 4"; FLIGHTS default "desert forest" (configs/flights/<f>_continuous.yaml)
# Environment: ODASLIVE (the odaslive binary of an ODAS build; default /tmp/odas-build/bin/odaslive),
#   MODEL_DESERT, MODEL_FOREST (exported models; default /tmp/exp/desert.pt, /tmp/exp/forest.pt),
#   MANIFEST (default ../shared/data/dev/manifest.csv), SKYEAR (default build/bin/skyear).
# Without ODAS it says how to build one and runs the toolkit rows only.
set -euo pipefail
out="$1"; seeds="${2:-0 1 2 3 4}"; flights="${3:-desert forest}"
root="$(cd "$(dirname "$0")/.." && pwd)"
skyear="${SKYEAR:-$root/build/bin/skyear}"
manifest="${MANIFEST:-$root/../shared/data/dev/manifest.csv}"
odaslive="${ODASLIVE:-/tmp/odas-build/bin/odaslive}"
py=/usr/bin/python3  # Debian's, with numpy and yaml
array="$root/configs/arrays/circular7.yaml"
mkdir -p "$out"
have_odas=1
if [ ! -x "$odaslive" ]; then
  have_odas=0
  cat >&2 <<MSG
compare_localisation: no ODAS build at $odaslive (set ODASLIVE); the ODAS rows are skipped. To build one:
  apt-get install -y libconfig-dev libfftw3-dev libasound2-dev libpulse-dev
  git clone https://github.com/introlab/odas /tmp/odas-src    # or the search tool's fetch of github:introlab/odas
  cmake -S /tmp/odas-src -B /tmp/odas-build -DCMAKE_BUILD_TYPE=Release && cmake --build /tmp/odas-build
  ODASLIVE=/tmp/odas-build/bin/odaslive $0 $*
MSG
fi
plain=(--set search.responder.weighting=phat --set search.responder.retro_seconds=1 --set search.localizer.irls_iterations=0
       --set search.localizer.angular_weights=false --set search.consensus.enabled=false --set search.consensus.max_elevation_deg=90)
cpu() { /usr/bin/time -f "%U %S" -o "$1" "${@:2}"; }  # user + system CPU seconds of a command into $1
for f in $flights; do
  case "$f" in desert) model="${MODEL_DESERT:-/tmp/exp/desert.pt}";; forest) model="${MODEL_FOREST:-/tmp/exp/forest.pt}";;
    *) echo "unknown flight $f (desert|forest)" >&2; exit 2;; esac
  for seed in $seeds; do
    d="$out/${f}_seed$seed"
    mkdir -p "$d"
    if [ ! -f "$d/truth.json" ]; then
      "$skyear" --log-level warn simulate-flight --config "$root/configs/flights/${f}_continuous.yaml" --seed "$seed" \
        --manifest "$manifest" --out "$d" > "$d/simulate.log" 2>&1 || { cat "$d/simulate.log"; exit 1; }
    fi
    for peer in toolkit plain; do
      [ -f "$d/$peer/summary.json" ] && continue
      extra=(); [ "$peer" = plain ] && extra=("${plain[@]}")
      cpu "$d/$peer.cpu" "$skyear" --threads 1 --log-level warn run --model "$model" --array "$array" --config "$root/configs/default.yaml" \
        --input "$d/array.wav" --poses "$d/poses.csv" --out "$d/$peer.events.jsonl" --no-always-on "${extra[@]}" > "$d/$peer.log" 2>&1 \
        || { cat "$d/$peer.log"; exit 1; }
      "$skyear" --log-level warn evaluate-flight --events "$d/$peer.events.jsonl" --truth "$d/truth.json" --out "$d/$peer" > /dev/null 2>&1
    done
    if [ "$have_odas" = 1 ] && [ ! -f "$d/odas_ssl/summary.json" ]; then
      $py "$root/bench/odas_convert.py" wav2raw "$d/array.wav" "$d/array.raw" > "$d/odas_convert.log"
      $py "$root/bench/odas_config.py" "$array" "$d/array.raw" "$d/odas_ssl.json" "$d/odas_sst.json" > "$d/odas.cfg"
      (cd "$d" && cpu odas.cpu "$odaslive" -c odas.cfg > odas.log 2>&1) || { cat "$d/odas.log"; exit 1; }
      rm -f "$d/array.raw"
      for kind in sst ssl; do
        $py "$root/bench/odas_convert.py" directions "$d/odas_$kind.json" "$d/odas_$kind.csv" --kind $kind >> "$d/odas_convert.log"
        cpu "$d/odas_$kind.localize.cpu" "$skyear" --log-level warn localize --directions "$d/odas_$kind.csv" --poses "$d/poses.csv" \
          --config "$root/configs/default.yaml" --audio "$d/array.wav" --out "$d/odas_$kind.events.jsonl" > "$d/odas_$kind.log" 2>&1 \
          || { cat "$d/odas_$kind.log"; exit 1; }
        "$skyear" --log-level warn evaluate-flight --events "$d/odas_$kind.events.jsonl" --truth "$d/truth.json" --out "$d/odas_$kind" \
          > /dev/null 2>&1
      done
    fi
    rm -f "$d/array.wav"  # 43 MB; rerun the simulation (same seed) to get it back
  done
done
$py - "$out" "$seeds" "$flights" "$have_odas" <<'PY'
import json, math, os, statistics as st, sys
out, seeds, flights, have_odas = sys.argv[1], sys.argv[2].split(), sys.argv[3].split(), sys.argv[4] == "1"
NEAR = {"desert": 10.0, "forest": 20.0}  # the nearest pass is 7.1 m (desert) and 15.8 m (forest) from the victim
peers = [("toolkit", "toolkit default (Sentinel-gated)"), ("plain", "plain GCC-PHAT + LS (Sentinel-gated)")]
if have_odas:
    peers += [("odas_sst", "ODAS SST tracks (always on)"), ("odas_ssl", "ODAS SSL strongest pot (always on)")]
def cpu(path):
    try:
        u, s = open(path).read().split()[-2:]
        return float(u) + float(s)
    except (OSError, ValueError):
        return math.nan
def fmt(v, f="{:.1f}"):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f.format(v)
print("| flight | seed | peer | DoAs | usable | used | median DoA error, used (deg) | near victim: used, median (deg) | final error (m) | CPU s / flight s |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
finals = {}
for f in flights:
    for seed in seeds:
        d = f"{out}/{f}_seed{seed}"
        truth = json.load(open(f"{d}/truth.json"))
        victim = truth["victim"]["position_m"]
        seconds = truth["audio"]["duration_s"]
        for key, name in peers:
            sfile = f"{d}/{key}/summary.json"
            if not os.path.exists(sfile):
                continue
            s = json.load(open(sfile))
            near = []
            for line in open(f"{d}/{key}.events.jsonl"):
                e = json.loads(line)
                if e["type"] != "doa" or not e["usable"] or "refused" in e:
                    continue
                o, u = e["origin"], e["world_direction"]
                v = [victim[i] - o[i] for i in range(3)]
                r = math.sqrt(sum(c * c for c in v))
                if r <= NEAR[f]:
                    dot = sum(u[i] * v[i] for i in range(3)) / r / math.sqrt(sum(c * c for c in u))
                    near.append(math.degrees(math.acos(max(-1.0, min(1.0, dot)))))
            if key.startswith("odas"):
                c = (cpu(f"{d}/odas.cpu") + cpu(f"{d}/{key}.localize.cpu")) / seconds
            else:
                c = cpu(f"{d}/{key}.cpu") / seconds
            used = s["usable_doas"] - s.get("refused_doas", 0)
            fe = s["final_error_m"]
            finals.setdefault((f, key), []).append(fe)
            print(f"| {f} | {seed} | {name} | {s['doas']} | {s['usable_doas']} | {used} | {fmt(s.get('median_used_doa_error_deg'))} | "
                  f"{len(near)}, {fmt(st.median(near) if near else None)} | {fmt(fe, '{:.2f}') if fe is not None else 'no fix'} | {fmt(c, '{:.4f}')} |")
print()
print("| flight | peer | fixes | median final error (m) | worst (m) |")
print("| --- | --- | --- | --- | --- |")
for f in flights:
    for key, name in peers:
        fs = finals.get((f, key), [])
        ok = [v for v in fs if v is not None]
        print(f"| {f} | {name} | {len(ok)}/{len(fs)} | {fmt(st.median(ok) if ok else None, '{:.2f}')} | {fmt(max(ok) if ok else None, '{:.2f}')} |")
PY

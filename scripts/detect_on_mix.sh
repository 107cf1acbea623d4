#!/usr/bin/env bash
# Runs `skyear detect` on every file of a `skyear mix` folder and counts, from labels.csv,
# the victim files in which a trigger's clip overlaps the victim span and the victim-free
# files with any trigger.
# Usage: scripts/detect_on_mix.sh MODEL MIX_DIR [detect options...]
set -euo pipefail
model="$1"; dir="$2"; shift 2
skyear="$(dirname "$0")/../build/bin/skyear"
found=0; victims=0; alarms=0; free=0
while IFS=, read -r file label start end distance snr; do
  [ "$file" = "file" ] && continue
  out=$("$skyear" --threads 1 --log-level warn detect --model "$model" --input "$dir/$file" "$@")
  triggers=$(printf '%s\n' "$out" | grep '"type":"trigger"' || true)
  if [ "$label" = "1" ]; then
    victims=$((victims + 1))
    # A trigger finds the victim when its clip [clip_start_s, clip_end_s) overlaps [start, end).
    hit=$(printf '%s\n' "$triggers" | /usr/bin/python3 -c "
import json, sys
s, e = float(sys.argv[1]), float(sys.argv[2])
print(int(any(t['clip_start_s'] < e and t['clip_end_s'] > s for t in map(json.loads, filter(None, sys.stdin.read().splitlines())))))" "$start" "$end")
    found=$((found + hit))
  else
    free=$((free + 1))
    [ -n "$triggers" ] && alarms=$((alarms + 1))
  fi
done < "$dir/labels.csv"
echo "detect_on_mix: model $model, folder $dir, options [$*]:"
[ "$victims" -gt 0 ] && echo "  victim span found in $found of $victims victim files"
[ "$free" -gt 0 ] && echo "  triggers in $alarms of $free victim-free files"

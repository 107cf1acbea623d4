#!/usr/bin/env bash
# Soak test of the flight program: a simulated flyover looped to MINUTES of 7-channel 48 kHz
# audio, piped into skyear-onboard as raw s16le on stdin with its poses streamed through a
# FIFO (each loop's poses shifted by the loop's length), then the same audio and poses as
# files through `skyear run`. Prints peak RSS at 1, 10 and 60 minutes of audio (from the
# program's status lines), CPU seconds per flight second, and both event counts (which must
# be equal: the stream drops and repeats nothing).
# Environment: MANIFEST (default the dev corpus), SKYEAR / ONBOARD (default build/bin/...).
# Usage: scripts/soak_onboard.sh MODEL OUT_DIR [MINUTES] [SEED]
#   e.g. scripts/soak_onboard.sh models/desert.pt runs/soak 60
set -euo pipefail
model="$1"; out="$2"; minutes="${3:-60}"; seed="${4:-0}"
root="$(cd "$(dirname "$0")/.." && pwd)"
skyear="${SKYEAR:-$root/build/bin/skyear}"
onboard="${ONBOARD:-$root/build/bin/skyear-onboard}"
manifest="${MANIFEST:-$root/../shared/data/dev/manifest.csv}"
array="$root/configs/arrays/circular7.yaml"
mkdir -p "$out"
if [ ! -f "$out/flight/poses.csv" ]; then
  "$skyear" --log-level warn simulate-flight --config "$root/configs/flights/desert.yaml" --manifest "$manifest" \
    --seed "$seed" --out "$out/flight"
fi
# The looped recording as s16 (raw for the stream, WAV for skyear run: the same samples) and
# the looped pose log.
if [ ! -f "$out/loop_poses.csv" ]; then
  /usr/bin/python3 - "$out" "$minutes" <<'PY'
import sys, wave, numpy as np, torchaudio
out, minutes = sys.argv[1], float(sys.argv[2])
audio, rate = torchaudio.load(f"{out}/flight/array.wav")  # [channels, frames], float
pcm = (audio.clamp(-1, 32767 / 32768).numpy().T * 32768).round().astype("<i2")  # [frames, channels]
frames, channels = pcm.shape
loops = int(np.ceil(minutes * 60 * rate / frames))
with wave.open(f"{out}/loop.wav", "wb") as w:
    w.setnchannels(channels); w.setsampwidth(2); w.setframerate(rate)
    for _ in range(loops):
        w.writeframes(pcm.tobytes())
length = frames / rate
rows = [l.strip() for l in open(f"{out}/flight/poses.csv") if l.strip()]
header, body = rows[0], [r.split(",") for r in rows[1:]]
with open(f"{out}/loop_poses.csv", "w") as f:
    f.write(header + "\n")
    for k in range(loops):
        for r in body:
            t = float(r[0])
            if t < length or k == loops - 1:
                f.write(",".join([repr(t + k * length)] + r[1:]) + "\n")
print(f"soak: {loops} loops of {length:.1f} s ({loops * length / 60:.1f} min, {channels} ch at {rate} Hz)")
PY
fi
opts="--model $model --array $array"
fifo="$out/poses.fifo"
rm -f "$fifo"; mkfifo "$fifo"
cat "$out/loop_poses.csv" > "$fifo" &
# The WAV's 44-byte header off: the same s16le samples, through stdin.
/usr/bin/time -v -o "$out/onboard.time" bash -c "tail -c +45 '$out/loop.wav' | '$onboard' $opts --config '$root/configs/onboard.yaml' \
  --stdin --format s16le --pose-stream '$fifo' --events '$out/onboard.jsonl' --status-seconds 60" > "$out/onboard.log" 2>&1
/usr/bin/time -v -o "$out/run.time" "$skyear" --threads 1 --log-level warn run $opts --config "$root/configs/default.yaml" \
  --input "$out/loop.wav" --poses "$out/loop_poses.csv" --no-always-on --out "$out/run.jsonl" > "$out/run.log" 2>&1
/usr/bin/python3 - "$out" <<'PY'
import json, re, sys
out = sys.argv[1]
def events(path):
    lines = [l for l in open(path) if '"type":"summary"' not in l]
    return lines, json.loads(open(path).readlines()[-1])
a, sa = events(f"{out}/onboard.jsonl")
b, sb = events(f"{out}/run.jsonl")
rss = {}
for line in open(f"{out}/onboard.log"):
    m = re.search(r"onboard: (\d+) s of audio, .* ([0-9.]+) CPU s per flight s, peak RSS (\d+) MiB", line)
    if m: rss[int(m.group(1))] = (float(m.group(2)), int(m.group(3)))
print(f"soak: {sa['audio_seconds'] / 60:.1f} min of audio, {sa['input']}, poses {sa['poses']}")
for minute in (1, 10, 60):
    s = minute * 60
    if s in rss: print(f"  peak RSS at {minute:>2} min: {rss[s][1]} MiB (CPU s per flight s so far {rss[s][0]:.4f})")
print(f"  skyear-onboard: {len(a)} events ({sa['triggers']} triggers, {sa['doas']} DoAs, {sa['positions']} fixes, "
      f"{sa['no_pose_windows']} no_pose), {sa['cpu_s_per_flight_s']['process']:.4f} CPU s per flight s, peak RSS {sa['peak_rss_mib']:.0f} MiB")
print(f"  skyear run:     {len(b)} events, peak RSS {sb['peak_rss_mib']:.0f} MiB")
print(f"  events identical: {a == b}")
PY

#!/usr/bin/env bash
# The main job on the built-in default, no external data: builds the toolkit (installing
# packages if needed), then synthetic corpus -> corpus report -> test audio by the paper's
# protocol (with and without a victim) -> log-Mel features (training mixes and one test
# file) -> a tiny MAE trained on the synthetic desert mixes -> its calibrated threshold ->
# an evaluation against the baselines on fresh test audio -> the exported TorchScript model ->
# the streaming Sentinel on one mixed file -> a simulated flyover through `skyear run` and
# the flight program `skyear-onboard` (poses streamed), and prints what it made.
# Output: runs/demo/ (or the folder given as $1).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/demo}"
bash scripts/build.sh release
skyear=build/bin/skyear
cfg=configs/default.yaml
seed=7
run() { echo "+ $*" >&2; "$@"; }
rm -rf "$out"
run $skyear synth-corpus --out "$out/corpus" --seconds 40 --seed $seed
run $skyear corpus --manifest "$out/corpus/manifest.csv" --json "$out/corpus_report.json"
run $skyear mix --config $cfg --manifest "$out/corpus/manifest.csv" --scenario desert --height 5 --count 4 \
  --seed $seed --out "$out/mix/desert_h5"
run $skyear mix --config $cfg --manifest "$out/corpus/manifest.csv" --scenario desert --height 5 --count 4 \
  --victim-free --seed $seed --out "$out/mix/desert_h5_free"
run $skyear features --config $cfg --manifest "$out/corpus/manifest.csv" --scenario desert --count 256 \
  --output "$out/features/desert_train.h5"
run $skyear features --config $cfg --input "$out/mix/desert_h5/desert_h5_victim_00000.wav" \
  --output "$out/features/desert_h5_victim_00000.h5"
run $skyear train --config $cfg --manifest "$out/corpus/manifest.csv" --scenario desert --model tiny --epochs 4 \
  --seed $seed --set train.samples_per_epoch=512 --set train.validation_samples=128 --set train.warmup_epochs=1 \
  --set train.base_lr=2e-3 \
  --out "$out/train/desert_tiny_rho0.1"
run $skyear calibrate --checkpoint "$out/train/desert_tiny_rho0.1" --config $cfg --manifest "$out/corpus/manifest.csv" \
  --set calibrate.victims_per_height=10 --set calibrate.victim_free=20
run $skyear evaluate --checkpoint "$out/train/desert_tiny_rho0.1" --config $cfg --manifest "$out/corpus/manifest.csv" \
  --count 10 --set evaluate.dense_ae.training_mixes=128 --set evaluate.dense_ae.epochs=3 --out "$out/eval/desert_tiny"
run $skyear export --checkpoint "$out/train/desert_tiny_rho0.1" --out "$out/models/desert_tiny.pt"
mkdir -p "$out/detect"
run $skyear detect --model "$out/models/desert_tiny.pt" --input "$out/mix/desert_h5/desert_h5_victim_00000.wav" \
  --plot "$out/detect/desert_h5_victim_00000.png" | tee "$out/detect/desert_h5_victim_00000.jsonl"
# A short flyover of the synthetic corpus (three 2 s hovers past the victim), the onboard chain
# over its 7 channels, and its evaluation against the simulator's truth.
mkdir -p "$out/flight"
cat > "$out/flight/flight.yaml" <<EOF_FLIGHT
base_config: $(cd "$(dirname "$cfg")" && pwd)/$(basename "$cfg")
scenario: $(cd "$(dirname "$cfg")" && pwd)/scenarios/desert.yaml
array: $(cd "$(dirname "$cfg")" && pwd)/arrays/circular7.yaml
seed: $seed
trajectory:
  waypoints_m: [[-10, 5, 5], [10, 5, 5]]
  spacing_m: 10
  hover_seconds: 2
EOF_FLIGHT
run $skyear simulate-flight --config "$out/flight/flight.yaml" --manifest "$out/corpus/manifest.csv" --out "$out/flight/sim"
run $skyear --threads 1 run --model "$out/models/desert_tiny.pt" --array configs/arrays/circular7.yaml --config $cfg \
  --input "$out/flight/sim/array.wav" --poses "$out/flight/sim/poses.csv" --out "$out/flight/events.jsonl"
run $skyear evaluate-flight --events "$out/flight/events.jsonl" --truth "$out/flight/sim/truth.json" --out "$out/flight/eval"
# The flight program (runtime only) on the same flight, its poses streamed through a FIFO as
# a flight controller would send them: the same events as skyear run's (both on one thread,
# as the flight computer runs them: LibTorch's sums differ in the last bits with the thread count).
rm -f "$out/flight/poses.fifo" && mkfifo "$out/flight/poses.fifo"
cat "$out/flight/sim/poses.csv" > "$out/flight/poses.fifo" &
run build/bin/skyear-onboard --log-level warn --model "$out/models/desert_tiny.pt" --array configs/arrays/circular7.yaml \
  --config configs/onboard.yaml --input "$out/flight/sim/array.wav" --pose-stream "$out/flight/poses.fifo" \
  --events "$out/flight/onboard_events.jsonl" > /dev/null
grep -v '"type":"summary"' "$out/flight/events.jsonl" > "$out/flight/run_events.tmp"
grep -v '"type":"summary"' "$out/flight/onboard_events.jsonl" | cmp -s - "$out/flight/run_events.tmp" \
  || { echo "demo: skyear-onboard's events differ from skyear run's" >&2; exit 1; }
rm -f "$out/flight/run_events.tmp" "$out/flight/poses.fifo"
echo
echo "demo: made under $out/"
echo "  corpus/            synthetic corpus (WAV + manifest.csv), corpus_report.json"
echo "  mix/*/             12 s test audio, labels.csv, mix.json (provenance), resolved_config.yaml"
echo "  features/*.h5      log-Mel [clips, 64, 96] with frontend attributes (open with h5py)"
echo "  train/*/           tiny MAE: last/ and best/ checkpoints, metrics.jsonl, loss.png, train.log,"
echo "                     calib.json (D_th and its metrics), calib_scores.h5, calib.png"
echo "  eval/*/            results.csv, baselines.csv, summary.json, accuracy_vs_rho.png, auc_vs_rho.png"
echo "  models/*.pt        frozen TorchScript archive with skyear_meta.json (torch.jit.load in Python)"
echo "  detect/*           the Sentinel on one mixed file: triggers and summary (JSON lines), score timeline"
echo "  flight/            a simulated 3-hover flyover (sim/: array.wav, poses.csv, truth.json), skyear run's"
echo "                     events.jsonl, and eval/: observations.csv, summary.json, flyover.png;"
echo "                     onboard_events.jsonl: the same events from skyear-onboard with streamed poses"
head -3 "$out/mix/desert_h5/labels.csv"

#!/usr/bin/env python3
"""One table and one figure from several `skyear evaluate --snr-db` folders, a labelled row each.

For comparisons that span evaluation runs (models of other airframes, fine-tuned or trained from
scratch): each row is a detector of one folder at its calibrated threshold, with its false
alarms per hour, SNR50 and SNR90 and its detection rate per SNR. Standard library only; the
figure is drawn by gnuplot (run without a shell) when it is installed.

usage: scripts/snr_table.py --out DIR ROW [ROW ...]
  ROW is LABEL=FOLDER[:DETECTOR] (DETECTOR: mae, dense-ae or band-energy; default mae), e.g.
  scripts/snr_table.py --out docs/results/airframe "Bebop model as is=runs/air_a" \\
      "from scratch, 1 min=runs/air_d" "dense AE, 1 min=runs/air_d:dense-ae"
Writes DIR/table.md and DIR/detection_vs_snr.png (with DIR/detection_vs_snr.dat, its data).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys


def load_row(spec):
    if "=" not in spec:
        raise SystemExit(f"row '{spec}': expected LABEL=FOLDER[:DETECTOR]")
    label, rest = spec.split("=", 1)
    folder, _, detector = rest.partition(":")
    detector = detector or "mae"
    path = os.path.join(folder, "summary.json")
    try:
        with open(path) as f:
            summary = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        raise SystemExit(f"{path}: cannot read the evaluation summary ({e})")
    if summary.get("mode") != "snr":
        raise SystemExit(f"{path}: mode '{summary.get('mode')}', expected an `evaluate --snr-db` folder")
    for scenario, s in summary["scenarios"].items():
        for m in s["models"]:
            if m.get("detector") == detector:
                return {"label": label, "folder": folder, "detector": detector, "scenario": scenario, "model": m,
                        "manifest": summary.get("manifest", "")}
    raise SystemExit(f"{path}: no detector '{detector}' (have: "
                     + ", ".join(m.get("detector", "?") for s in summary["scenarios"].values() for m in s["models"]) + ")")


def detection(model):
    """{snr_db: detection rate} of a summary.json model entry."""
    return {float(d["snr_db"]): d["detection_rate"] for d in model["detection_by_snr"]}


def auc(model):
    return {float(d["snr_db"]): d["auc"] for d in model["auc_by_snr"]}


def db(model, key):
    """The crossing as evaluate wrote it: a value, or its note ("at or below -15 dB", "not reached")."""
    value = model.get(key + "_db")
    if value is None:
        return model.get(key + "_note", "not reached")
    return f"{value:.1f} dB"


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("rows", nargs="+")
    args = ap.parse_args(argv[1:])
    rows = [load_row(r) for r in args.rows]
    snrs = sorted({s for r in rows for s in detection(r["model"])})
    os.makedirs(args.out, exist_ok=True)

    lines = ["| row | detector (scoring) | evaluation corpus | FA/h | SNR50 | SNR90 | detection at "
             + " / ".join(f"{s:g}" for s in snrs) + " dB | window AUC at the same SNRs |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        m = r["model"]
        det, aucs = detection(m), auc(m)
        scoring = m.get("score_norm") or m.get("scoring", {}).get("chosen", "")
        # The MAE's adaptive score and k of n, named as calibration names them (the baselines'
        # chosen names already carry them).
        adaptive = m.get("adaptive", {})
        if m.get("score_norm"):
            if adaptive.get("mode", "none") != "none":
                scoring += "+" + adaptive["mode"]
            if adaptive.get("confirm_n", 1) > 1:
                scoring += f"+{adaptive['confirm_k']}of{adaptive['confirm_n']}"
        lines.append(f"| {r['label']} | {r['detector']} ({scoring}) | {os.path.basename(r['manifest'])} | "
                     f"{m['false_alarms_per_hour']:.1f} | {db(m, 'snr50')} | {db(m, 'snr90')} | "
                     + " / ".join("-" if s not in det else f"{det[s]:.2f}" for s in snrs) + " | "
                     + " / ".join("-" if s not in aucs else f"{aucs[s]:.3f}" for s in snrs) + " |")
    table = os.path.join(args.out, "table.md")
    with open(table + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(table + ".tmp", table)

    data = os.path.join(args.out, "detection_vs_snr.dat")
    with open(data + ".tmp", "w") as f:
        for r in rows:
            f.write(f"# {r['label']}\n")
            for s, v in sorted(detection(r["model"]).items()):
                f.write(f"{s:g} {v:.6f}\n")
            f.write("\n\n")
    os.replace(data + ".tmp", data)
    gnuplot = shutil.which("gnuplot")
    if gnuplot:
        png = os.path.join(args.out, "detection_vs_snr.png")
        plots = ", ".join(f"'{data}' index {i} with linespoints title '{r['label'].replace(chr(39), '')}'"
                          for i, r in enumerate(rows))
        script = (f"set terminal pngcairo size 900,600; set output '{png}.tmp'; set key bottom right; "
                  "set xlabel 'victim-span SNR (dB)'; set ylabel 'detection rate at the calibrated D_{th}'; "
                  "set yrange [0:1.02]; set grid; set arrow from graph 0, first 0.9 to graph 1, first 0.9 nohead dt 2; "
                  f"plot {plots}\n")
        subprocess.run([gnuplot], input=script, text=True, check=True)
        os.replace(png + ".tmp", png)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

#!/usr/bin/env python3
"""Where a detector's highest victim-free windows lie: at a change of background recording or not.

Reads score files that `skyear calibrate` (RUN/calib_scores.h5) and `skyear evaluate`
(EVAL/scores/*.h5) write. A window is "at a change" when the UAV recording heard longest in it
(`window_recording`) differs from that of the window before or after it in the same audio.
Scores are put in victim-free MADs above the victim-free median, so files compare.

Usage: /usr/bin/python3 scripts/recording_change_windows.py SCORES.h5 [SCORES.h5 ...]
(needs h5py and numpy: Debian's python3-h5py)
"""
import sys

import h5py
import numpy as np


def analyse(path):
    with h5py.File(path, "r") as f:
        audio = f["window_audio"][()]
        score = f["window_score"][()]
        recording = f["window_recording"][()]
        has_victim = f["audio_has_victim"][()].astype(bool)[audio]
    free = score[~has_victim]
    median = np.median(free)
    mad = np.median(np.abs(free - median))
    z = (score - median) / mad
    same_audio_before = np.r_[False, audio[1:] == audio[:-1]]
    same_audio_after = np.r_[audio[:-1] == audio[1:], False]
    change_before = same_audio_before & np.r_[False, recording[1:] != recording[:-1]]
    change_after = same_audio_after & np.r_[recording[:-1] != recording[1:], False]
    at_change = change_before | change_after
    free_index = np.where(~has_victim)[0]
    ranked = free_index[np.argsort(-z[free_index])]
    away = free_index[~at_change[free_index]]
    return (f"{path}: {len(free_index)} victim-free windows, {at_change[free_index].mean():.2f} of them at a change; "
            f"of the 10 highest {at_change[ranked[:10]].mean():.2f}, of the 40 highest {at_change[ranked[:40]].mean():.2f}; "
            f"highest {z[free_index].max():.1f} MADs, highest away from changes {z[away].max():.1f}")


def main(paths):
    if not paths:
        print(__doc__.strip().splitlines()[-2], file=sys.stderr)
        return 2
    for path in paths:
        try:
            print(analyse(path))
        except (OSError, KeyError) as e:
            print(f"{path}: cannot read the window scores ({e})", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

#!/usr/bin/env python3
"""Golden values for calibrate/metrics and calibrate/gamma_fit, computed by scikit-learn
(roc_auc_score, including max_fpr: McClish-standardised pAUC) and SciPy (gamma.fit with
floc=0, gamma.ppf). Writes <out>/metrics_cases.json; see tests/fixtures/metrics/README.md.

Usage: /usr/bin/python3 scripts/make_metrics_fixture.py tests/fixtures/metrics
"""
import json
import os
import sys

import numpy as np
import scipy
import scipy.stats
import sklearn
from sklearn.metrics import roc_auc_score


def main(out_dir):
    rng = np.random.default_rng(20261214)
    cases = []
    # (positives, negatives, separation, rounding): rounding makes ties.
    for n_pos, n_neg, sep, decimals in [(20, 30, 1.0, None), (50, 200, 0.5, 1), (7, 5, 2.0, None),
                                        (100, 100, 0.0, 2), (300, 900, 1.5, 1), (3, 40, -0.5, None)]:
        pos = rng.normal(sep, 1.0, n_pos)
        neg = rng.normal(0.0, 1.0, n_neg)
        scores = np.concatenate([pos, neg])
        if decimals is not None:
            scores = np.round(scores, decimals)
        labels = np.concatenate([np.ones(n_pos, int), np.zeros(n_neg, int)])
        order = rng.permutation(len(scores))
        scores, labels = scores[order], labels[order]
        case = {"scores": [float(s) for s in scores], "labels": [int(l) for l in labels],
                "auc": float(roc_auc_score(labels, scores)), "pauc": {}}
        for max_fpr in (0.05, 0.1, 0.3, 0.5):
            case["pauc"][str(max_fpr)] = float(roc_auc_score(labels, scores, max_fpr=max_fpr))
        cases.append(case)
    gammas = []
    for shape, scale, n in [(2.5, 0.4, 500), (0.8, 3.0, 300), (12.0, 0.1, 1000)]:
        x = rng.gamma(shape, scale, n)
        k, loc, theta = scipy.stats.gamma.fit(x, floc=0)
        gammas.append({"values": [float(v) for v in x], "shape": float(k), "scale": float(theta),
                       "quantiles": {str(q): float(scipy.stats.gamma.ppf(q, k, loc=0, scale=theta))
                                     for q in (0.5, 0.9, 0.99, 0.999)}})
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "metrics_cases.json"), "w") as f:
        json.dump({"provenance": f"scikit-learn {sklearn.__version__}, scipy {scipy.__version__}, numpy {np.__version__}; "
                                 "scripts/make_metrics_fixture.py, numpy seed 20261214",
                   "roc": cases, "gamma": gammas}, f)


if __name__ == "__main__":
    main(sys.argv[1])

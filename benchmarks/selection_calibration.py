"""The calibration table of ``selection_cv.py``: how often the cross-validated choice is right, by
the probability the ranker gives it, raw and with each fold's own fitted temperature."""

from __future__ import annotations

import numpy as np
from cv_scores import pct, right

from gbc_plugins.selectors.ranker_model import listwise_loss, load_weights, softmax
from gbc_plugins.selectors.ranker_training import SHIPPED, calibrate, ranked_scores

CONFIDENCE_BINS = (0.0, 0.5, 0.8, 0.95, 1.0 + 1e-9)
"""Bins of the chosen part's probability in the calibration table."""


def calibration_lines(real, real_feats, extra_feats, test_feats, models: list[tuple[np.ndarray, object]]) -> list[str]:
    """How often the cross-validated choice (family-5fold ``models``, uncalibrated) is right (AO, or
    CO most people) per bin of the probability the ranker gives it: the raw softmax, and calibrated
    as the shipped training does (each fold's temperature fitted on its own held-out families: nested)."""
    calibrated = [
        (test, calibrate(model, [f for f, t in zip(real_feats, test) if not t] + list(extra_feats), SHIPPED))
        for test, model in models
    ]
    columns, loss = {}, {}
    for name, fold_set in (("raw softmax", models), ("calibrated", calibrated)):
        choices, confidence, temperatures, scored = [None] * len(real), [0.0] * len(real), [], []
        for test, model in fold_set:
            temperatures.append(model.temperature)
            for k in np.flatnonzero(test):
                scores = ranked_scores(model, test_feats[k], SHIPPED) / model.temperature
                prob = softmax(scores)
                choices[k], confidence[k] = test_feats[k].labels[int(np.argmax(prob))], float(prob.max())
                ranked = np.isfinite(scores)  # the parts the selector ranks (not its surface fragments)
                if test_feats[k].votes[ranked].sum() > 0:
                    scored.append((scores[ranked], test_feats[k].votes[ranked]))
        columns[name] = (choices, confidence, temperatures)
        loss[name] = listwise_loss(
            [s for s, _ in scored], [v / v.sum() for _, v in scored], np.full(len(scored), 1 / len(scored)), 1.0
        )
    lines = [
        "",
        "Calibration (family-5fold): how often the choice is right, by the probability the ranker gives it "
        "(AO objects: AO; CO objects: most people), objects × seeds. The choices are the same in both columns "
        "(a temperature does not change the ranking); 'calibrated' divides the scores by a temperature fitted, "
        "in each training fold, on that fold's own held-out families, as `gbc train-ranker` does for the shipped "
        "weights:",
        "",
        "| probability of the chosen part | " + " | ".join(f"{n}: object-seeds | {n}: right" for n in columns) + " |",
        "|---|" + "---:|---:|" * len(columns),
    ]
    for lo, hi in zip(CONFIDENCE_BINS[:-1], CONFIDENCE_BINS[1:]):
        cells = []
        for choices, confidence, _ in columns.values():
            rows = [k for k, p in enumerate(confidence) if lo <= p < hi]
            hits = sum(right(real[k], choices[k]) for k in rows)
            cells += [str(len(rows)), pct((hits, len(rows))) if rows else "—"]
        lines.append(f"| {lo:.2f} to {min(hi, 1.0):.2f} | " + " | ".join(cells) + " |")
    summary = []
    for name, (choices, confidence, _) in columns.items():
        hits = sum(right(s, c) for s, c in zip(real, choices))
        summary.append(
            f"{name}: mean probability {np.mean(confidence):.2f} against {100 * hits / len(real):.0f} % right, "
            f"cross-entropy against the votes {loss[name]:.3f}"
        )
    lines += [
        "",
        "; ".join(summary)
        + " (lower is better). Temperatures fitted in the five training folds: "
        + ", ".join(f"{t:.2f}" for t in columns["calibrated"][2])
        + f"; in the shipped weights (every object): {load_weights().temperature:.2f}.",
    ]
    return lines

"""The reliability diagram as a PNG (OpenCV drawing; no plotting library)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np

WIDTH, HEIGHT, MARGIN = 560, 520, 70


def reliability_png(calibration: dict[str, Any], path: Path, title: str) -> None:
    """Bars of the fraction correct per confidence bin, the diagonal, the counts, the ECE and
    the precision at tau (``calibration`` as :func:`~.evaluation.calibration_report` gives)."""
    img = np.full((HEIGHT, WIDTH, 3), 255, dtype=np.uint8)
    x0, y0 = MARGIN, HEIGHT - MARGIN
    side = min(WIDTH - 2 * MARGIN, HEIGHT - 2 * MARGIN)

    def at(cx: float, cy: float) -> tuple[int, int]:
        return round(x0 + cx * side), round(y0 - cy * side)

    font = cv2.FONT_HERSHEY_SIMPLEX
    total = max(sum(int(b['count']) for b in calibration['bins']), 1)
    for b in calibration['bins']:
        if not b['count'] or b['accuracy'] is None:
            continue
        p, q = at(float(b['low']) + 0.005, float(b['accuracy'])), at(float(b['high']) - 0.005, 0)
        cv2.rectangle(img, p, q, (200, 140, 60), -1)
        gap = at(float(b['low']) + 0.005, float(b['mean_confidence']))
        gap_end = at(float(b['high']) - 0.005, float(b['accuracy']))
        cv2.rectangle(img, gap, gap_end, (90, 90, 230), 1)
        share = at(float(b['low']) + 0.01, 1.02)
        cv2.putText(img, f"{100 * int(b['count']) / total:.0f}%", share, font, 0.33,
                    (80, 80, 80), 1, cv2.LINE_AA)
    cv2.line(img, at(0, 0), at(1, 1), (60, 60, 60), 1, cv2.LINE_AA)
    tau = float(calibration['tau'])
    cv2.line(img, at(tau, 0), at(tau, 1), (40, 160, 40), 1, cv2.LINE_AA)
    cv2.rectangle(img, at(0, 0), at(1, 1), (0, 0, 0), 1)
    for k in range(6):
        v = k / 5
        cv2.putText(img, f'{v:.1f}', (at(v, 0)[0] - 10, y0 + 18), font, 0.4, (0, 0, 0), 1,
                    cv2.LINE_AA)
        cv2.putText(img, f'{v:.1f}', (x0 - 32, at(0, v)[1] + 4), font, 0.4, (0, 0, 0), 1,
                    cv2.LINE_AA)
    cv2.putText(img, 'confidence', (x0 + side // 2 - 40, y0 + 40), font, 0.5, (0, 0, 0), 1,
                cv2.LINE_AA)
    cv2.putText(img, 'fraction correct (IoU >= 0.5)', (8, MARGIN - 24), font, 0.45, (0, 0, 0),
                1, cv2.LINE_AA)
    at_tau = calibration['at_tau']
    lines = [title, f"ECE {calibration['ece']:.3f}   {calibration['predictions']} masks",
             f"conf >= {tau}: {at_tau['count']} masks, precision {at_tau['precision']}"]
    for k, line in enumerate(lines):
        cv2.putText(img, line, (x0 + 8, MARGIN + 18 + 18 * k), font, 0.42, (0, 0, 0), 1,
                    cv2.LINE_AA)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), img):
        raise OSError(f'could not write {path}')

"""The held-out metrics of tools/train_detector.py (precision, recall, AP@0.5), checked
on hand-counted cases: ranked by score over all frames, one match per ground truth, the
VOC 2010+ all-point interpolation. Needs no torch (the tool imports it only to train)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def tool(load_tool):
    """tools/train_detector.py as a module."""
    return load_tool("train_detector")


class Canned:
    """A detector that returns each frame's listed (x0, y0, x1, y1, score), in any order."""

    def detect(self, frame):
        return [SimpleNamespace(x0=a, y0=b, x1=c, y1=d, score=s) for a, b, c, d, s in frame]


BOX = (0.0, 0.0, 10.0, 10.0)


def test_a_second_box_on_a_matched_plume_is_a_false_positive(tool):
    # frame 1: the plume boxed twice (both IoU 1); frame 2: found once
    samples = [([(*BOX, 0.9), (*BOX, 0.8)], BOX), ([(*BOX, 0.7)], BOX)]
    m = tool.evaluate(Canned(), samples)
    # ranked 0.9 TP, 0.8 FP, 0.7 TP: precision 1, 1/2, 2/3; recall 1/2, 1/2, 1
    # AP = 1/2 * 1 + 1/2 * 2/3 (the envelope at recall 1 is 2/3)
    assert m["map50"] == pytest.approx(0.5 + 1 / 3, abs=1e-4)
    assert m["precision"] == pytest.approx(2 / 3, abs=1e-4)
    assert m["recall"] == 1.0


def test_ranked_by_score_across_frames_not_by_frame(tool):
    loose = (0.0, 0.0, 10.0, 25.0)  # IoU 0.4 with BOX: a miss at 0.5
    # a confident empty-frame box and a confident loose box outrank both hits
    samples = [
        ([(*BOX, 0.3)], BOX),
        ([(*loose, 0.95)], BOX),
        ([(*BOX, 0.99)], None),
        ([(*BOX, 0.2), (*loose, 0.9)], BOX),  # listed out of order: sorted by score
    ]
    m = tool.evaluate(Canned(), samples)
    # ranked 0.99 FP, 0.95 FP, 0.9 FP, 0.3 TP, 0.2 TP: precision at the hits 1/4, 2/5
    # recall 1/3 then 2/3 of the three plumes; AP = 1/3 * 2/5 + 1/3 * 2/5
    assert m["map50"] == pytest.approx(2 / 3 * 0.4, abs=1e-4)
    assert m["recall"] == pytest.approx(2 / 3, abs=1e-4)
    assert m["precision"] == pytest.approx(0.4, abs=1e-4)
    assert m["frames"] == 4 and m["frames_with_plume"] == 3


def test_a_perfect_detector_scores_one_and_a_silent_one_zero(tool):
    samples = [([(*BOX, 0.9)], BOX), ([], None), ([(*BOX, 0.5)], BOX)]
    assert tool.evaluate(Canned(), samples)["map50"] == 1.0
    silent = [([], BOX), ([], None)]
    assert tool.evaluate(Canned(), silent)["map50"] == 0.0

"""Batch evaluation: plain-data results, failures as values, same answers as single runs."""

from __future__ import annotations

import mrsfd
import numpy as np
import pytest


def test_batch_matches_single_runs_and_keeps_failures():
    table = mrsfd.evaluate_batch(
        start_s=[10.5, 10.5, 10.6],
        duration_s=[0.6, -0.2, 0.4],
        unbalance_phase_deg=[240.0, 240.0, 60.0],
    )
    assert list(table.columns[:4]) == ["T_s", "dT_s", "psi_deg", "R_um"]
    assert table["status"].tolist() == [0, 1, 0]
    assert "duration_s" in table["message"][1]
    assert np.isnan(table["R_um"][1])
    single = mrsfd.simulate(
        current=mrsfd.LinearCurrentRamp.drop(10.6, 0.4),
        unbalance_phase_deg=60.0,
        t_end_s=11.2,
        record=False,
    )
    assert table["R_um"][2] == pytest.approx(single.max_radial_displacement * 1e6, abs=1e-6)


def test_batch_broadcasts_the_phase_and_checks_lengths():
    table = mrsfd.evaluate_batch(start_s=[10.67], duration_s=[0.0])
    assert table["psi_deg"].tolist() == [240.0]
    with pytest.raises(mrsfd.InvalidInputError, match="one length"):
        mrsfd._core.evaluate_batch(
            mrsfd.Model().to_dict(),
            mrsfd.CosineRamp.article_run_up().to_dict(),
            (1.0, 0.0),
            np.array([10.5, 10.6]),
            np.array([0.6]),
            np.array([240.0, 240.0]),
        )


def test_run_down_rise_batch():
    table = mrsfd.evaluate_batch(
        start_s=[10.5],
        duration_s=[0.6],
        speed=mrsfd.CosineRamp.article_run_down(),
        from_a=0.0,
        to_a=1.0,
    )
    assert table["status"].tolist() == [0]
    assert 100 < table["R_um"][0] < 2000

"""imuq.plot.rate_and_drops: the output-rate panel's numbers (records and drops per second, per 1 s bin)."""
from __future__ import annotations

import numpy as np

from imuq.plot import rate_and_drops


def test_steady_rate_is_flat_including_the_last_partial_bin() -> None:
    t = 0.01 + np.arange(497) * 0.01  # 100 Hz from 0.01 s to 4.97 s: the last bin holds 97 records
    tb, rate, drops = rate_and_drops(t, None)
    assert np.allclose(tb, [0.01, 1.01, 2.01, 3.01, 4.01])
    assert np.allclose(rate, 100.0)
    assert np.all(drops == 0)


def test_drops_are_per_second() -> None:
    t = np.arange(300) * 0.01  # 3 s at 100 Hz
    lost = np.zeros(300)
    lost[150] = 7  # 7 frames lost before the record at 1.5 s
    tb, rate, drops = rate_and_drops(t, lost)
    assert list(drops) == [0.0, 7.0, 0.0]
    assert np.allclose(rate, 100.0)

"""The compass of `imuq view` in a real browser (issue 20): a 9-axis estimate's heading from north, a 6-axis
one's said to be relative. Played back from files written here (no device needed); the test reads the needle's
rotation and the texts from the DOM and compares them with the heading computed independently from the
quaternions (the body's x axis projected on the east-north plane)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from selenium.webdriver.support.ui import WebDriverWait

from imuq import csvio
from viewproc import View

HEADINGS = [0.0, 30.0, 90.0, 135.0, 200.0, 315.5]  # compass degrees: clockwise from north


def quat_of_heading(h_deg: float, tilt_deg: float) -> np.ndarray:
    """Body->ENU: nose at compass heading h (yaw_ENU = 90 - h), rolled by tilt (which must not change it)."""
    yaw = math.radians(90.0 - h_deg)
    qz = np.array([math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
    r = math.radians(tilt_deg)
    qx = np.array([math.cos(r / 2), math.sin(r / 2), 0, 0])
    w1, x1, y1, z1 = qz
    w2, x2, y2, z2 = qx
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def independent_heading(q: np.ndarray) -> float:
    w, x, y, z = q / np.linalg.norm(q)
    nose = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z)])  # R[:, 0] east, north
    return math.degrees(math.atan2(nose[0], nose[1])) % 360.0


def _file(path: Path, nine: bool) -> np.ndarray:
    q = np.array([quat_of_heading(h, 20.0 * k) for k, h in enumerate(HEADINGS)])
    comments = ["imuq replay: arith=f32 mode=ahrs heading=magnetometer mag=columns"] if nine else ["6-axis"]
    csvio.write_quat_csv(path, np.arange(len(q)) * 1.0, q, comments=comments)
    return q


def _shown(driver):
    return driver.execute_script("""
        const v = window.imuqView, r = v.rendered;
        if (!r || !r.frame) return null;
        return {t_us: r.frame.t_us, transform: document.getElementById('needle').getAttribute('transform'),
                heading: document.getElementById('heading').textContent,
                source: document.getElementById('heading-source').textContent,
                data: document.getElementById('compass').dataset.source};""")


def test_compass_shows_the_heading_of_a_nine_axis_estimate(driver, tmp_path: Path) -> None:
    for nine in (True, False):
        path = tmp_path / f"est{int(nine)}.csv"
        q = _file(path, nine)
        view = View(str(path))
        try:
            driver.get(view.url)
            wait = WebDriverWait(driver, 60, poll_frequency=0.05)
            for k in range(len(HEADINGS)):
                driver.execute_script("const s = document.getElementById('slider'); s.value = String(arguments[0]);"
                                      "s.dispatchEvent(new Event('input'));", k + 0.5)
                r = wait.until(lambda d: (x := _shown(d)) and x["t_us"] == k * 1_000_000 and x)
                want = independent_heading(q[k])
                assert abs(want - HEADINGS[k]) < 1e-9
                angle = float(r["transform"][len("rotate("):-1])
                assert abs((angle - want + 180) % 360 - 180) < 0.006, (angle, want)
                assert abs((float(r["heading"][:-1]) - want + 180) % 360 - 180) <= 0.05 + 1e-9
                if nine:
                    assert r["data"] == "magnetometer" and "from north" in r["source"]
                else:
                    assert r["data"] == "relative" and "relative" in r["source"]
        finally:
            view.kill()

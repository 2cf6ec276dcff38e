"""texstab simulate --ramp: JSON contract, waterfall plot, refused options."""

from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner

from texstab.cli.main import main


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_ramp_json_and_waterfall(tmp_path):
    """Short run-up of a stable orbit (1 g mm at 2500 rad/s) from the HBM orbit: the
    motion stays synchronous (its 1x part is the whole amplitude, no whirl)."""
    plot = tmp_path / "ramp.png"
    result = run("simulate", "--unbalance", "1g*mm", "--ramp", "2500:2600", "--duration",
                 "0.02", "--steps", "16", "--window", "2", "--from", "hbm", "--json",
                 "--plot", str(plot))
    assert result.exit_code == 0, result.output
    d = json.loads(result.output)
    revs = (2500 * 0.02 + 0.5 * 5000 * 0.02**2) / (2 * math.pi)
    assert d["failure"] == "" and d["revolutions"] == pytest.approx(revs, rel=1e-3)
    speeds = d["speed_rad_s"]
    assert len(speeds) == int(revs // 2) and 2500 < speeds[0] < speeds[-1] < 2600
    for name in ("A", "B"):
        amp, sync, sub = (d[k][name] for k in ("amplitude_C", "synchronous_C", "subsynchronous_C"))
        assert all(abs(s / a - 1) < 0.05 for s, a in zip(sync, amp, strict=True))
        assert max(sub) < 0.1 * min(amp)
    assert d["whirl_speed_rad_s"] is None and d["quasi_static_threshold_rad_s"] is None
    assert plot.stat().st_size > 10_000


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--ramp", "2500"), "--ramp must be START:STOP"),
        (("--ramp", "0:2500"), "start speed must be positive"),
        (("--ramp", "2500:2600", "--duration", "-1"), "duration must be positive"),
        (("--ramp", "2500:2600", "--speed", "2500"), "--speed and --ramp exclude each other"),
        (("--ramp", "2500:2600", "--revolutions", "5"), "--revolutions and --ramp exclude"),
    ],
)
def test_bad_ramps_are_refused(args, message):
    result = CliRunner().invoke(main, ["simulate", *args])
    assert result.exit_code == 2 and message in result.output, result.output

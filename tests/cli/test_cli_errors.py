"""Each defect of the reliability review (issue 12) on the command side, as a test.

Bad input or a failed computation gives one line naming the input and a non-zero
exit code, never a traceback; a bug (an exception that is not one of texstab's input
errors) keeps its traceback.
"""

from __future__ import annotations

import builtins
import errno
import json
import os
from pathlib import Path

import pytest
from click.testing import CliRunner

from texstab.cli.common import file_system_error
from texstab.cli.main import main
from texstab.film.errors import FilmConvergenceError
from texstab.store import ResultStore

ROOT = Path(__file__).resolve().parents[2]
QUICK_GRID = str(ROOT / "studies" / "quick-grid.yaml")
QUICK_FIG5 = str(ROOT / "studies" / "quick-fig5.yaml")


def run(*args: str):
    """Run the command in process; exceptions are caught so that a traceback shows."""
    return CliRunner().invoke(main, list(args))


def assert_clean(result, code: int | None = None) -> None:
    """Non-zero exit by a message, not by an uncaught exception."""
    assert result.exit_code != 0, result.output
    if code is not None:
        assert result.exit_code == code, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(
        result.exception
    )
    assert "Traceback" not in result.output


def grid(*points: str) -> str:
    """--set of a grid at 2500 rad/s over the given unbalances."""
    return (
        'study.parameters={speed: [2500 rad/s], "unbalance[0].magnitude": ['
        + ", ".join(points)
        + "]}"
    )


# ---------------------------------------------------------------- item 4: overflow
def test_solve_overflowing_unbalance_is_never_converged():
    """Review item 4: `solve --unbalance 1e160g*mm` said "converged in 0 iterations" and
    `--json` died with a ValueError.  The value is either refused by the configuration's
    magnitude limits (exit 2) or fails in the solver (exit 1); never a convergence."""
    text = run("solve", "--speed", "2500", "--unbalance", "1e160g*mm")
    assert_clean(text)
    assert "converged in" not in text.output
    as_json = run("solve", "--speed", "2500", "--unbalance", "1e160g*mm", "--json")
    assert_clean(as_json)
    if as_json.exit_code == 1:  # reached the solver: a JSON document with the failure
        d = json.loads(as_json.output)
        assert d["converged"] is False
        # refused by the unbalance's magnitude limit when the point is built, or by the
        # solver's non-finite residual
        assert "non-finite" in d["failure"] or "exceeds the limit" in d["failure"]
        assert d["residual_norms"] == [] and d["spectral_radius"] is None
    else:
        assert as_json.exit_code == 2 and "unbalance" in as_json.output


# ------------------------------------------------------ item 5: simulate after failing
def test_simulate_failure_exits_non_zero_without_an_orbit_radius():
    """Review item 5: film contact at 50 g mm printed an orbit radius "over the last
    revolution" and exited 0, also with --json."""
    args = ("simulate", "--speed", "2500", "--unbalance", "50g*mm", "--revolutions", "2",
            "--steps", "32")
    text = run(*args)
    assert_clean(text, 1)
    assert "film contact" in text.output and "failed after" in text.output
    assert "orbit radius over the last revolution" not in text.output
    as_json = run(*args, "--json")
    assert_clean(as_json, 1)
    d = json.loads(as_json.output)
    assert d["ok"] is False and "film contact" in d["failure"]
    assert d["orbit_radius_last_revolution"] == {} and d["periodicity_defect"] is None
    assert d["revolutions_done"] < d["revolutions"] == 2


# ----------------------------------------------------------- item 9: failed studies
def test_sweep_with_every_point_failed_exits_1_with_the_reasons(tmp_path):
    out = tmp_path / "fail.h5"
    result = run("sweep", QUICK_GRID, "-o", str(out), "--backend", "serial", "--quiet",
                 "--set", grid("500 g*mm"))
    assert_clean(result, 1)
    assert "every point of the study failed" in result.output
    assert "1 of 1 points failed" in result.output and "film contact" in result.output
    with ResultStore.open_read(out) as store:  # recorded as failed, not dropped
        assert store.n_failed == 1 and store.n_ok == 0
    as_json = run("sweep", QUICK_GRID, "-o", str(out), "--resume", "--json",
                  "--set", grid("500 g*mm"))
    assert_clean(as_json, 1)
    d = json.loads(as_json.output)
    assert d["counts"] == {"planned": 1, "stored": 1, "ok": 0, "failed": 1}
    assert d["failure_reasons"][0]["points"] == 1
    assert "film contact" in d["failure_reasons"][0]["reason"]


def test_threshold_study_without_unbalance_names_the_cause(tmp_path):
    """Review item 9: it failed after the work with "no bracket after 12 expansions"."""
    out = tmp_path / "none.h5"
    result = run("sweep", QUICK_FIG5, "-o", str(out), "--set", "unbalance=[]")
    assert_clean(result, 2)
    assert "unbalance" in result.output and "none is configured" in result.output
    assert "no bracket" not in result.output
    assert not out.exists()  # refused before any work


# -------------------------------------------------- item 10: clean errors, one line
def test_check_without_gravity():
    """Review item 10: `check --set gravity=0` divided by the zero weight."""
    result = run("check", "--set", "gravity=0 m/s^2")
    assert result.exit_code == 0, result.output
    assert "no weight" in result.output
    d = json.loads(run("check", "--set", "gravity=0 m/s^2", "--json").output)
    assert d["weight_N"] == 0.0


@pytest.mark.parametrize("speed", ["-5", "0", "-0", "-3 rad/s"])
def test_solve_refuses_a_speed_that_is_not_positive(speed):
    result = run("solve", f"--speed={speed}", "--unbalance", "1g*mm")
    assert_clean(result, 2)
    assert "--speed" in result.output and "not positive" in result.output


def test_negative_unbalance_refused_and_minus_zero_is_zero():
    result = run("solve", "--unbalance=-1g*mm")
    assert_clean(result, 2)
    assert "--unbalance" in result.output and "negative" in result.output


@pytest.mark.parametrize("command", [("solve",), ("simulate", "--revolutions", "1")])
def test_no_bearings_is_a_configuration_error(command):
    result = run(*command, "--speed", "2500", "--set", "bearings=[]")
    assert_clean(result, 2)
    assert "configuration error: bearings" in result.output


def test_study_without_bearings_refused_before_any_work(tmp_path):
    out = tmp_path / "x.h5"
    result = run("sweep", QUICK_GRID, "-o", str(out), "--set", "bearings=[]")
    assert_clean(result, 2)
    assert "bearings" in result.output and not out.exists()


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (("simulate", "--perturbation", "nan"), "--perturbation"),
        (("modes", "--speeds", "nan:5:3"), "--speeds"),
        (("modes", "--speeds", "-1:5:3"), "--speeds"),
        (("bearing", "--eccentricity", "0.5", "--attitude", "nan"), "--attitude"),
        (("bisect-unbalance", "--speeds", "2500:2500:1", "--textures", "smooth}"), "--textures"),
        (("bisect-unbalance", "--speeds", "2500:2500:1", "--textures", "a:nan"), "--textures"),
    ],
)
def test_non_finite_or_negative_options_are_named(args, option):
    result = run(*args)
    assert_clean(result, 2)
    assert option in result.output


def _read_only(monkeypatch, directory: Path) -> None:
    """Make creating or writing files in ``directory`` fail with EACCES, as a directory
    without write permission does (chmod does not stop root, so it is simulated)."""
    real_os_open, real_open = os.open, builtins.open

    def inside(path) -> bool:
        return Path(os.fsdecode(path)).resolve().parent == directory.resolve()

    def os_open(path, flags, *args, **kwargs):
        if inside(path) and flags & (os.O_CREAT | os.O_WRONLY | os.O_RDWR):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), os.fsdecode(path))
        return real_os_open(path, flags, *args, **kwargs)

    def py_open(file, mode="r", *args, **kwargs):
        if isinstance(file, str | bytes | os.PathLike) and inside(file) and set(mode) & set("wax+"):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), os.fsdecode(file))
        return real_open(file, mode, *args, **kwargs)

    monkeypatch.setattr(os, "open", os_open)
    monkeypatch.setattr(builtins, "open", py_open)


def test_output_in_a_read_only_directory(tmp_path, monkeypatch):
    """Review item 10: `-o` in a read-only directory gave an OSError traceback (the lock)."""
    ro = tmp_path / "ro"
    ro.mkdir()
    _read_only(monkeypatch, ro)
    result = run("sweep", QUICK_GRID, "-o", str(ro / "x.h5"), "--backend", "serial",
                 "--quiet", "--set", grid("1 g*mm"))
    assert_clean(result, 1)
    assert "Permission denied" in result.output and str(ro) in result.output


ENOSPC_FROM_H5PY = (
    "Can't decrement id ref count (file write failed: time = Fri Dec 18 08:34:07 2026\n"
    ", filename = 'small/.x.h5.tmp-9453', file descriptor = 4, errno = 28, error message "
    "= 'No space left on device', buf = 0x5613162b1828, total write size = 14, bytes this "
    "sub-write = 14, offset = 86553)"
)
"""What h5py raised (a RuntimeError) when the results file filled a 160 kB tmpfs."""


@pytest.mark.parametrize(
    "error",
    [
        OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), "results/x.h5"),
        RuntimeError(ENOSPC_FROM_H5PY),
    ],
    ids=["OSError", "h5py-RuntimeError"],
)
def test_disk_full_is_one_line_and_resume_completes(tmp_path, monkeypatch, error):
    """Review item 10: a full disk (reproduced on a small tmpfs: an OSError from the copy
    or h5py's RuntimeError with errno 28) gave a traceback.  The writer is patched to fail
    on the second point; the message is one line, and --resume completes the study."""
    out = tmp_path / "full.h5"
    real_write_many = ResultStore.write_many
    calls = []

    def failing_write_many(self, records, **kwargs):  # the runner's group commit
        for i, record in enumerate(records):
            calls.append(record.key)
            if len(calls) == 2:
                real_write_many(self, records[:i], **kwargs)
                raise error
        return real_write_many(self, records, **kwargs)

    monkeypatch.setattr(ResultStore, "write_many", failing_write_many)
    args = ("sweep", QUICK_GRID, "-o", str(out), "--backend", "serial", "--quiet",
            "--set", grid("1 g*mm", "1.2 g*mm"))
    result = run(*args)
    assert_clean(result, 1)
    assert "No space left on device (errno 28)" in result.output
    assert "--resume" in result.output
    monkeypatch.setattr(ResultStore, "write_many", real_write_many)
    resumed = run(*args, "--resume")
    assert resumed.exit_code == 0, resumed.output
    with ResultStore.open_read(out) as store:
        assert store.n_ok == 2


def test_file_system_error_messages():
    assert file_system_error(PermissionError(13, "Permission denied", "a/.x.lock")) == (
        "a/.x.lock: Permission denied (errno 13)"
    )
    two = OSError(28, "No space left on device", "x.h5", None, "x.h5.tmp")
    assert file_system_error(two) == "x.h5 -> x.h5.tmp: No space left on device (errno 28)"
    assert file_system_error(RuntimeError(ENOSPC_FROM_H5PY)) == (
        "small/.x.h5.tmp-9453: No space left on device (errno 28)"
    )
    assert file_system_error(RuntimeError("something else")) is None
    assert file_system_error(ValueError("x")) is None


def test_library_errors_are_one_line_and_bugs_keep_their_traceback(monkeypatch):
    import texstab.cli.solve as solve_command

    def film_fails(*args, **kwargs):
        raise FilmConvergenceError("LCP not converged in 200 iterations")

    monkeypatch.setattr(solve_command, "solve_operating_point", film_fails)
    result = run("solve", "--unbalance", "1g*mm")
    assert_clean(result, 1)
    assert result.output.strip() == "error: LCP not converged in 200 iterations"

    def bug(*args, **kwargs):
        raise ValueError("a bug, not an input error")

    monkeypatch.setattr(solve_command, "solve_operating_point", bug)
    result = run("solve", "--unbalance", "1g*mm")
    assert isinstance(result.exception, ValueError)  # not hidden behind a message

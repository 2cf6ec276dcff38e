"""The dask-jobqueue SLURM recipe of docs/cluster.md generates the batch script it promises.

No SLURM here: the job script is generated and checked, never submitted.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[2] / "docs" / "cluster.md"
BLOCKS = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.DOTALL)


def test_the_slurm_recipe_generates_the_documented_job_script(capsys):
    pytest.importorskip("dask_jobqueue")
    create, submit = BLOCKS
    assert "cluster.scale" in submit and "cluster.scale" not in create
    namespace: dict = {}
    exec(compile(create, str(DOC), "exec"), namespace)
    try:
        script = namespace["script"]
        lines = script.splitlines()
        assert lines[0] == "#!/usr/bin/env bash"
        for directive in ("-p normal", "-A my-project", "-t 08:00:00", "--mem=4G"):
            assert f"#SBATCH {directive}" in lines
        assert "export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1" in lines
        (command,) = [ln for ln in lines if "distributed.cli.dask_worker" in ln]
        assert command.startswith("/shared/texstab-venv/bin/python -m distributed.cli.dask_worker")
        assert namespace["cluster"].scheduler_address in command
        assert re.search(r"--nthreads 1\b", command)
        assert capsys.readouterr().out.strip() == script.strip()
    finally:
        namespace["cluster"].close()

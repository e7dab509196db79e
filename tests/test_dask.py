"""A study dispatched to a real dask.distributed LocalCluster of 2 worker processes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from paretogait import Study, open_study
from paretogait.testing.toy import chebyshev_two_anchor

distributed = pytest.importorskip("distributed", reason="install the 'distributed' extra")


@pytest.mark.slow
def test_study_on_a_local_dask_cluster(toy_two, tmp_path: Path) -> None:
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1") as cluster:
        path = toy_two(search='name = "lattice"\ndivisions = 6',
                       executor=f'dask"\naddress = "{cluster.scheduler_address}')
        summary = Study.from_file(path, out=tmp_path / "dask.h5").run(progress=False)
        worker_pids = {w.pid for w in cluster.workers.values()}
    st = open_study(tmp_path / "dask.h5")
    assert summary.n_evaluations == 7 and summary.n_failed == 0
    used = {int(w.rsplit(":", 1)[1]) for w in st.columns["worker"]}
    assert used <= worker_pids and len(used) == 2, (used, worker_pids)
    for r in st.rows("search"):
        w = st.columns["w"][r]
        if w.min() > 0:
            np.testing.assert_allclose(st.columns["F"][r], chebyshev_two_anchor(w), atol=1e-6)


def test_unreachable_scheduler_is_a_clear_error(toy_two, tmp_path: Path) -> None:
    from paretogait.errors import ConfigError

    path = toy_two(executor='dask"\naddress = "tcp://127.0.0.1:1"\nconnect_timeout = 1.0\n#')
    out = tmp_path / "new" / "x.h5"
    with pytest.raises(ConfigError, match="cannot reach the Dask scheduler"):
        Study.from_file(path, out=out).run(progress=False)
    # found before the study file (or its folder) is made
    assert not out.exists() and not out.parent.exists()


def test_unreachable_scheduler_leaves_a_stored_study_untouched(toy_two, tmp_path: Path) -> None:
    from paretogait.errors import ConfigError

    out = tmp_path / "x.h5"
    local = toy_two(search='name = "lattice"\ndivisions = 2', executor="serial")
    Study.from_file(local, out=out).run(progress=False)
    before = out.read_bytes()
    remote = toy_two(search='name = "lattice"\ndivisions = 2',
                     executor='dask"\naddress = "tcp://127.0.0.1:1"\nconnect_timeout = 1.0\n#')
    with pytest.raises(ConfigError, match="cannot reach the Dask scheduler"):
        Study.from_file(remote, out=out, resume=True).run(progress=False)
    assert out.read_bytes() == before

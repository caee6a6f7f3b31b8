"""tdesign.kernels (the package): the design as the kernels' parameter vector, its cache, and
the kernels' thread settings.

Plain enough to run uncompiled (``make mutation`` runs it with ``NUMBA_DISABLE_JIT=1``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from types import SimpleNamespace

import numba
import numpy as np
import pytest

import tdesign.kernels as k
from tdesign.design import Design
from tdesign.kernels import grid as kg


def _design(i: int) -> Design:
    return Design(name=f"d{i}", b0=0.06 + 1e-4 * i, b1=0.03, h0=0.05, h1=0.02, l0=0.06, mass=0.2,
                  t_min=1.0, t_max=12.0, k_central=310.0 + i, k_lateral=90.0)


def test_the_vector_is_the_fields_in_the_order_the_kernels_index() -> None:
    k._PARAMS_CACHE.clear()  # a forked test process may hold vectors computed before
    d = _design(3)
    p = k.design_params(d)
    assert k.PARAMS == ("b0", "b1", "h0", "h1", "l0", "weight", "t_min", "t_max", "k_central", "k_lateral")
    assert p.tolist() == [d.b0, d.b1, d.h0, d.h1, d.l0, d.weight, d.t_min, d.t_max, d.k_central, d.k_lateral]
    assert p.dtype == np.float64
    assert not p.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        p[0] = 1.0


def test_the_cache_returns_the_same_vector_and_is_bounded() -> None:
    k._PARAMS_CACHE.clear()
    designs = [_design(i) for i in range(257)]
    first = [k.design_params(d) for d in designs[:256]]
    assert len(k._PARAMS_CACHE) == 256
    assert all(k.design_params(d) is p for d, p in zip(designs[:256], first, strict=True))
    assert len(k._PARAMS_CACHE) == 256  # hits add nothing
    k.design_params(designs[256])  # the 257th: the full cache is emptied first
    assert list(k._PARAMS_CACHE) == [id(designs[256])]
    assert k._PARAMS_CACHE[id(designs[256])][0] is designs[256]
    again = k.design_params(designs[0])  # recomputed, equal, a new array
    assert again is not first[0]
    assert np.array_equal(again, first[0])


def test_a_twin_design_gets_its_own_entry() -> None:
    k._PARAMS_CACHE.clear()
    a, b = _design(1), _design(1)
    pa, pb = k.design_params(a), k.design_params(b)
    assert pa is not pb
    assert np.array_equal(pa, pb)
    assert set(k._PARAMS_CACHE) == {id(a), id(b)}


def test_limit_threads_before_numba_sets_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delitem(sys.modules, "numba")  # as in a fresh worker process
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    for n, want in ((3, "3"), (1, "1"), (0, "1"), (-2, "1"), (2.9, "2")):
        k.limit_threads(n)  # type: ignore[arg-type]
        assert os.environ["NUMBA_NUM_THREADS"] == want, n
    assert "numba" not in sys.modules  # it was not imported for that


def test_limit_threads_with_numba_loaded_sets_the_thread_count() -> None:
    before = numba.get_num_threads()
    top = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
    env = os.environ.get("NUMBA_NUM_THREADS")
    try:
        k.limit_threads(1)
        assert k.kernel_threads() == numba.get_num_threads() == 1
        assert os.environ.get("NUMBA_NUM_THREADS") == env  # numba is loaded: the environment is left alone
        k.limit_threads(top + 5)  # more than numba started with: as many as it has
        assert k.kernel_threads() == top
        k.limit_threads(0)
        assert k.kernel_threads() == 1
        if top >= 2:
            k.limit_threads(2)
            assert k.kernel_threads() == 2
    finally:
        numba.set_num_threads(before)
    assert isinstance(k.kernel_threads(), int)


def test_kernels_cached_reads_numbas_cache_index(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    index = tmp_path / "grid_rows_serial.nbi"
    fake = SimpleNamespace(_cache=SimpleNamespace(_cache_file=SimpleNamespace(_index_path=str(index))))
    monkeypatch.setattr(kg, "grid_rows_serial", fake)
    assert k.kernels_cached() is False  # a fresh install: no index yet
    index.write_bytes(b"")
    assert k.kernels_cached() is True
    # a kernel without numba's cache (NUMBA_DISABLE_JIT) has nothing to compile
    monkeypatch.setattr(kg, "grid_rows_serial", SimpleNamespace())
    assert k.kernels_cached() is True
    monkeypatch.setattr(kg, "grid_rows_serial", SimpleNamespace(_cache=SimpleNamespace()))
    assert k.kernels_cached() is True

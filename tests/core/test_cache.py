"""The flux-table disk cache: an unwritable cache (a file, a read-only place, a write that
fails) costs neither the work nor the result; the call runs uncached with one warning."""

import warnings

import numpy as np
import pytest

from reduced import System
from reduced.core import cache as disk_cache
from reduced.theory.flux import flux_table

NB = np.linspace(10.0, 40.0, 5)


def _uncached():
    return flux_table(System(), NB, 0.5, cache=False).log_flux


def _one_cache_warning(call):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = call()
    kinds = [w.category for w in caught]
    assert kinds == [disk_cache.CacheWarning], [str(w.message) for w in caught]
    return out, str(caught[0].message)


def test_a_cache_path_that_is_a_file_runs_uncached_with_one_warning(tmp_path):
    f = tmp_path / "not-a-folder"
    f.write_text("x")
    tab, msg = _one_cache_warning(lambda: flux_table(System(), NB, 0.5, cache=f))
    np.testing.assert_array_equal(tab.log_flux, _uncached())
    assert not tab.from_cache and "not-a-folder" in msg
    assert f.read_text() == "x"


def test_an_environment_cache_that_is_a_file_runs_uncached(tmp_path, monkeypatch):
    f = tmp_path / "file"
    f.write_text("")
    monkeypatch.setenv("SANDDEMON_CACHE", str(f))
    tab, _ = _one_cache_warning(lambda: flux_table(System(), NB, 0.5))
    np.testing.assert_array_equal(tab.log_flux, _uncached())


def test_a_read_only_file_system_runs_uncached():
    # /proc refuses new folders even to root
    tab, _ = _one_cache_warning(lambda: flux_table(System(), NB, 0.5, cache="/proc/sanddemon-cache"))
    np.testing.assert_array_equal(tab.log_flux, _uncached())


def test_a_write_that_fails_after_the_work_keeps_the_result(tmp_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(disk_cache.os, "replace", refuse)
    tab, msg = _one_cache_warning(lambda: flux_table(System(), NB, 0.5, cache=tmp_path))
    np.testing.assert_array_equal(tab.log_flux, _uncached())
    assert "Permission denied" in msg
    assert not list((tmp_path / "flux").glob("*"))  # no temporary file left behind


def test_a_bad_cache_argument_is_named():
    with pytest.raises(ValueError, match="cache"):
        flux_table(System(), NB, 0.5, cache=3)

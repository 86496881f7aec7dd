"""The flux-table disk cache: an unwritable cache (a file, a read-only place, a write that
fails) costs neither the work nor the result; the call runs uncached with one warning. A
table altered, renamed or replaced by a pickle is rebuilt, never served."""

import pickle
import warnings

import numpy as np
import pytest

from reduced import System
from reduced.core import cache as disk_cache
from reduced.theory.flux import flux_table
from tests.hostile import Planted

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


# -- checksums: an altered table is rebuilt, never served ----------------------------------

def _entry(folder):
    (f,) = (folder / "flux").glob("*.npz")
    with np.load(f, allow_pickle=False) as data:
        return f, {k: data[k] for k in data.files}


def _rewrite(f, arrays):
    with open(f, "wb") as fh:
        np.savez(fh, **arrays)


def test_a_table_reversed_in_place_is_rebuilt_equal_to_a_fresh_one(tmp_path):
    flux_table(System(), NB, 0.5, cache=tmp_path)
    f, arrays = _entry(tmp_path)
    arrays["log_flux"] = arrays["log_flux"][::-1].copy()  # a valid file, its key and checksum kept
    _rewrite(f, arrays)
    with pytest.warns(disk_cache.CacheWarning, match="does not match its checksum"):
        tab = flux_table(System(), NB, 0.5, cache=tmp_path)
    assert not tab.from_cache
    np.testing.assert_array_equal(tab.log_flux, _uncached())
    again = flux_table(System(), NB, 0.5, cache=tmp_path)  # the rebuilt entry serves
    assert again.from_cache
    np.testing.assert_array_equal(again.log_flux, _uncached())


def test_a_table_under_another_key_is_not_served(tmp_path):
    flux_table(System(), NB, 0.5, cache=tmp_path)
    f, arrays = _entry(tmp_path)
    other = f.with_name("0" * 64 + ".npz")
    f.rename(other)
    with pytest.warns(disk_cache.CacheWarning, match="another key"):
        assert disk_cache.load("flux", "0" * 64, tmp_path) is None
    assert not other.exists()


def test_tables_without_a_checksum_are_rebuilt_with_one_warning(tmp_path, monkeypatch):
    monkeypatch.setattr(disk_cache, "_UNCHECKED", set())
    for h in (0.5, 0.6):
        flux_table(System(), NB, h, cache=tmp_path)
    for f in (tmp_path / "flux").glob("*.npz"):  # as an older version wrote them
        with np.load(f, allow_pickle=False) as data:
            _rewrite(f, {k: data[k] for k in data.files if k != "checksum"})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tabs = [flux_table(System(), NB, h, cache=tmp_path) for h in (0.5, 0.6)]
    assert [str(w.message) for w in caught if "without a checksum" in str(w.message)] and len(caught) == 1
    assert not any(t.from_cache for t in tabs)
    np.testing.assert_array_equal(tabs[0].log_flux, _uncached())


def test_a_pickle_planted_as_a_table_is_never_run(tmp_path):
    flux_table(System(), NB, 0.5, cache=tmp_path)
    f, _ = _entry(tmp_path)
    marker = tmp_path / "ran"
    f.write_bytes(pickle.dumps(Planted(marker)))
    with pytest.warns(disk_cache.CacheWarning, match="pickled"):
        tab = flux_table(System(), NB, 0.5, cache=tmp_path)
    assert not marker.exists()
    np.testing.assert_array_equal(tab.log_flux, _uncached())

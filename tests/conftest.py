import os

import pytest


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    """Keep the disk cache of every test run private and empty at the start."""
    old = os.environ.get("SANDDEMON_CACHE")
    os.environ["SANDDEMON_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if old is None:
        os.environ.pop("SANDDEMON_CACHE", None)
    else:
        os.environ["SANDDEMON_CACHE"] = old

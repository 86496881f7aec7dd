import pytest


@pytest.fixture
def template(warm_discs, request):
    """A warmed-up free disc gas in the box of the test module's ``N, W, H``."""
    m = request.module
    return warm_discs(m.N, m.W, m.H)

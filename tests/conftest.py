import pytest


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite tests/golden expectations from the compiler's output; "
                          "read the diff before committing")


@pytest.fixture
def update_golden(request):
    return request.config.getoption("--update-golden")

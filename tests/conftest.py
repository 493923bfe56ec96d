import pytest

from runner_progress import register as _progress


def pytest_configure(config):
    _progress(config)     # a line as each group of tests starts (tests/runner_progress.py)


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite tests/golden expectations from the compiler's output; "
                          "read the diff before committing")


@pytest.fixture
def update_golden(request):
    return request.config.getoption("--update-golden")

import signal
import sys
from pathlib import Path

import matplotlib
import pytest

# Every test draws off screen, with or without `make test`'s MPLBACKEND=Agg; set before any test
# module imports pyplot.
matplotlib.use("Agg")

# Let the tests import their shared helpers module.
sys.path.insert(0, str(Path(__file__).parent))

# Property-based tests (tests/test_properties.py): few examples in `make test`, many with RLBOOK_FUZZ=long.
try:
    import os

    from hypothesis import HealthCheck, settings

    settings.register_profile(
        "default",
        max_examples=25,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow],
        derandomize=True,
        database=None,
    )
    settings.register_profile(
        "long", max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
    )
    settings.load_profile("long" if os.environ.get("RLBOOK_FUZZ") == "long" else "default")
except ImportError:  # hypothesis is in the test extra; without it only tests/test_properties.py skips
    pass


# `make test` spreads the tests over the machine's cores (pytest-xdist, --dist loadgroup). Each
# module stays on one worker, so its module-scoped fixtures (experiments, a JupyterLab) run once,
# except these, whose tests are independent and mostly compile kernels: spread one by one.
SPREAD = {
    "test_conformance.py",
    "test_properties.py",
    "test_learners.py",
    "test_traces.py",
    "test_planning.py",
    "test_verdict_store.py",  # one thesis-scale study per test
}


def pytest_collection_modifyitems(config, items):
    import pytest

    for item in items:
        if item.path.name not in SPREAD:
            item.add_marker(pytest.mark.xdist_group(item.path.name))


@pytest.fixture
def close_figures():
    """Closes every figure a test leaves open. A module whose tests draw asks for it once, with
    ``pytestmark = pytest.mark.usefixtures("close_figures")``."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture
def sigint_raises():
    """SIGINT raises KeyboardInterrupt during the test, as in a terminal or a Jupyter kernel, even when
    the run started with SIGINT ignored (nohup, `make test &`): Python then installs no handler, and
    ``_thread.interrupt_main`` does nothing."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)

import sys
from pathlib import Path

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

"""FMI 2.0's rules at the native FMU's C interface: the pythonfmu FMU's tests, imported (see conftest)."""

from test_fmi_calls import *  # noqa: F403
from test_fuzz_calls import *  # noqa: F403

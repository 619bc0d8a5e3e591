"""One place for numba settings: every kernel is compiled with :func:`jit`.

The on-disk cache goes to ``NUMBA_CACHE_DIR`` when it is set (tests and CI set it);
otherwise to a per-user cache directory, because the package directory of an
installed package may be read-only and numba then fails at import time.
"""
import os
from typing import Any

if 'NUMBA_CACHE_DIR' not in os.environ:
    os.environ['NUMBA_CACHE_DIR'] = os.path.join(
        os.path.expanduser('~'), '.cache', 'bpuav_planner', 'numba')

import numba  # noqa: E402  (must come after NUMBA_CACHE_DIR is fixed)

if not numba.config.CACHE_DIR:
    numba.config.CACHE_DIR = os.environ['NUMBA_CACHE_DIR']


def jit(*args: Any, **kwargs: Any) -> Any:
    """``numba.njit`` with the project's defaults (cached, no GIL, no fastmath: bit-exact)."""
    kwargs.setdefault('cache', True)
    kwargs.setdefault('nogil', True)
    return numba.njit(*args, **kwargs)

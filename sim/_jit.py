"""numba's `njit` when numba is installed; otherwise a no-op, so the kernels run as Python."""

from __future__ import annotations

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency; this keeps sim/ usable without
    HAVE_NUMBA = False

    def njit(*args, **kwargs):
        """Returns the function unchanged (numba is not installed)."""
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda function: function
else:
    HAVE_NUMBA = True

__all__ = ["HAVE_NUMBA", "njit"]

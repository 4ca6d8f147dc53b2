"""The backend a bake step uses when its caller passed none: the CPU backend chosen now.

``core.backend`` imports the step modules (its numpy reference runs their numpy code), so the
steps reach it through this one call instead of importing it.
"""

from __future__ import annotations


def current(backend=None, sampler=None):
    """``backend``, or for None ``core.backend.cpu()``: the kernels when loaded, else numpy (and
    numpy with a ``sampler``: ``core.backend.resolve``)."""
    from litsphere.core.baking import (
        backend as backends,  # lazy: core.backend imports the bake steps
    )

    return backends.resolve(backend, sampler)

"""Placeholder until the numba implementation lands: falls back to Python."""

import warnings


def callbacks():
    from onewheel_mj.callbacks import python_impl

    warnings.warn("compiled callbacks not available; using the Python ones", stacklevel=2)
    return python_impl.passive, python_impl.act_dyn

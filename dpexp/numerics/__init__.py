"""Building blocks of every compiled component: the declared layouts of packed vectors (``layout``),
borrowed array views (``borrow``) and numba caches keyed on their sources (``jitcache``).

The bottom layer: imports nothing from dpexp.
"""

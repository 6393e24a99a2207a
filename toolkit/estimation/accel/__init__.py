"""Acceleration and process plumbing of the estimators: no estimation method lives here.

``trace`` records a model's ``f``/``g`` as straight-line code, ``kernel`` compiles the filter and simulation
passes from it, ``parallel`` runs the perturbed-parameter rows of a batch in a worker process, ``blas`` keeps
OpenBLAS single-threaded around the small matrices of an estimation. Imported by the estimators' modules, never
the other way round (tests/unit/test_layering.py).
"""

"""Sweeps (contract section 6): many scene variants, seeds and grid values, run on local worker
processes or a Ray cluster, one results row per run.

Kept free of heavy imports: worker processes import ``ehgrn.sweep.threads`` first, to pin
their BLAS and OpenMP threads before numpy loads.
"""

"""granstat: packing geometry and statistics of force networks in granular media.

A reproduction of J. H. Snoeijer, M. van Hecke, E. Somfai and W. van Saarloos,
"Packing geometry and statistics of force networks in granular media",
Phys. Rev. E 70, 011301 (2004).

Modules
-------
units      conventions (d = g = 1, m = (2r)^3, forces in mean weights) and Hertz law
engine     numba MD of 2D Hertzian packings under gravity (Sec. II-A)
ensemble   seeds and batches of realizations
io         the ``granstat.packings`` HDF5 format and atomic writes
analysis   forces, weights, n_c / n_b, slices, mergeable histograms (Secs. II-V)
theory     analytic results: Eq. (pfzdiv), q-model distributions, Table I
qmodel     the q-model with random connectivity and injection (Secs. VI-VII)
"""

__version__ = "0.1.0"


def warm_up() -> None:
    """Compile every numba kernel of granstat into its on-disk cache (``cache=True``).

    Parallel processes that compile the same kernels for the first time race on
    the cache files; the workflow calls this once, before any job starts."""
    from .engine import PackingParams, make_packing
    from .qmodel import QModel

    make_packing(PackingParams(n=20, width=5.0), seed=0)
    for lattice in ("2d", "2d3", "3d"):
        QModel(lattice=lattice, p=0.0 if lattice == "2d" else 0.3).run(3, 8, seed=0)

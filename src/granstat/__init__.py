"""granstat: packing geometry and statistics of force networks in granular media.

A reproduction of J. H. Snoeijer, M. van Hecke, E. Somfai and W. van Saarloos,
"Packing geometry and statistics of force networks in granular media",
Phys. Rev. E 70, 011301 (2004).

Modules
-------
units        conventions (d = g = 1, m = (2r)^3, forces in mean weights), the Hertz law; no numba
params       an ensemble's packing parameters (Sec. II-A), validated; no numba
packing      a static packing (the record every source gives) and its force balance; no numba
kernels      numba stepping loop: named settings and state, Status codes
engine       2D Hertzian packings under gravity (Sec. II-A): physics, preparation, driver
lammps       LAMMPS as a second engine for the same physics
ensemble     seeds and batches of realizations
io           the ``granstat.packings`` HDF5 format and atomic writes
importers    LAMMPS dumps and CSV into ``granstat.packings``
analysis     one packing's contact network: forces, weights, n_c / n_b (Secs. II-V)
measurement  an ensemble's observables as mergeable accumulators
stats        mergeable histograms, per-realization means, tail fits
summary      the paper's numbers from a measurement
theory       analytic results: Eq. (pfzdiv), q-model distributions, Table I
qmodel       the q-model with random connectivity and injection (Secs. VI-VII)
wallforces   what wall forces alone can tell (Sec. III-B, Table I)
reproduction the comparison with the paper, its tables and readings
plots        the figures
"""

__version__ = "0.2.0"


def warm_up() -> None:
    """Compile every numba kernel of granstat into its on-disk cache (``cache=True``).

    Parallel processes that compile the same kernels for the first time race on
    the cache files; the workflow calls this once, before any job starts."""
    from .engine import PackingParams, make_packing
    from .qmodel import QModel

    make_packing(PackingParams(n=20, width=5.0), seed=0)
    for lattice in ("2d", "2d3", "3d"):
        QModel(lattice=lattice, p=0.0 if lattice == "2d" else 0.3).run(3, 8, seed=0)

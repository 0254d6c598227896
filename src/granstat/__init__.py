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

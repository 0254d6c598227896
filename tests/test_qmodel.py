"""The q-model against its analytic results (Secs. VI-VII, Coppersmith et al. 1996)."""

import numba
import numpy as np
import pytest
from scipy import special

from granstat import theory
from granstat.qmodel import QModel


def _gamma_cdf(x, k):
    return special.gammainc(k, k * x)


def _hist_cdf(res, layers, which="w"):
    hist = (res.w_hist if which == "w" else res.qw_hist)[layers].sum(axis=0)
    edges = res.w_edges if which == "w" else res.qw_edges
    return edges[1:], np.cumsum(hist[:-1]) / hist.sum()


@pytest.mark.parametrize("lattice, n_c, size, d", [("2d", 2, 4096, 2), ("2d3", 3, 4096, 2), ("3d", 3, 64, 3)])
def test_stationary_weight_distribution_is_eq_qpw(lattice, n_c, size, d):
    res = QModel(lattice=lattice, injection=False).run(layers=300, size=size, seed=5, realizations=4)
    deep = slice(200, 300)
    x, cdf = _hist_cdf(res, deep)
    # Kolmogorov distance to the Gamma(n_c, n_c) CDF of Eq. (qpw)
    assert np.max(np.abs(cdf - _gamma_cdf(x, n_c))) < 0.01
    # <w^2> -> (n_c + 1) / n_c.  At finite depth it is still relaxing (Eq. pwrelax), so
    # extrapolate <w^2>(t) = a + b t^{-(d-1)/2} per realization; error from their scatter.
    t = np.arange(50, 300)
    basis = np.vstack([np.ones(t.size), t ** (-(d - 1) / 2)]).T
    limits = np.array([np.linalg.lstsq(basis, w2[50:300], rcond=None)[0][0] for w2 in res.w2])
    sem = limits.std(ddof=1) / np.sqrt(limits.size)
    assert abs(limits.mean() - theory.q_model_w2(n_c)) < 5 * sem + 2e-3
    # and Eq. (qpw) is a normalised density
    w = np.linspace(0, 30, 30001)
    assert np.trapezoid(theory.q_model_pw(w, n_c), w) == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("lattice", ["2d", "3d"])
def test_bond_quantity_is_exponential_eq_qpf(lattice):
    res = QModel(lattice=lattice, injection=False).run(layers=200, size=4096 if lattice == "2d" else 64, seed=9,
                                                       realizations=2)
    x, cdf = _hist_cdf(res, slice(100, 200), which="qw")
    assert np.max(np.abs(cdf - (1.0 - np.exp(-x)))) < 0.01
    # <(qw)^2> = <q^2><w^2> layer by layer (q independent of w, Sec. VII-B), with
    # <q^2> = 2 / (n (n + 1)) for Dirichlet(1, ..., 1)
    n = 2 if lattice == "2d" else 3
    q2 = 2 / (n * (n + 1))
    # averaged over layers 100..199 (the per-layer sampling error is ~2 % at this size)
    assert res.qw2[:, 100:].mean() == pytest.approx(q2 * res.w2[:, 100:].mean(), rel=0.01)
    assert res.qw2[:, 100:].mean() != pytest.approx(q2 * theory.q_model_w2(n - 1), rel=0.01)


@pytest.mark.parametrize("p", [0.3, 0.9])
def test_random_connectivity_fractions(p):
    res = QModel(lattice="3d", p=p, injection=True).run(layers=20, size=200, seed=3)
    counts = res.rho_counts[1:].sum(axis=0)
    frac = counts / counts.sum()
    expected = theory.random_connectivity_rho(p)
    sigma = np.sqrt(expected * (1 - expected) / counts.sum())
    assert np.all(np.abs(frac - expected) < 5 * sigma + 1e-4)


def test_fig10_caption_fractions():
    # Fig. 10: {0.00, 0.03, 0.24, 0.73} for p = 0.3 and {0.03, 0.19, 0.44, 0.34} for p = 0.9
    np.testing.assert_allclose(theory.random_connectivity_rho(0.3), [0.00, 0.03, 0.24, 0.73], atol=0.005)
    np.testing.assert_allclose(theory.random_connectivity_rho(0.9), [0.03, 0.19, 0.44, 0.34], atol=0.005)


def test_bottom_layer_takes_its_own_p():
    res = QModel(lattice="3d", p=0.3, p_bottom=0.9).run(layers=10, size=200, seed=1)
    np.testing.assert_allclose(res.rho(9), theory.random_connectivity_rho(0.9), atol=0.01)
    np.testing.assert_allclose(res.rho(8), theory.random_connectivity_rho(0.3), atol=0.01)


@pytest.mark.parametrize("lattice", ["2d", "2d3", "3d"])
def test_weight_conservation(lattice):
    size = 500 if lattice != "3d" else 40
    no_inj = QModel(lattice=lattice, injection=False, p=0.5 if lattice != "2d" else 0.0).run(50, size, seed=2)
    np.testing.assert_allclose(no_inj.total[0], no_inj.total[0, 0], rtol=1e-12)
    inj = QModel(lattice=lattice, injection=True).run(50, size, seed=2)
    np.testing.assert_allclose(np.diff(inj.total[0]), inj.sites, rtol=1e-12)


def test_result_is_independent_of_thread_count():
    model = QModel(lattice="3d", p=0.3)
    n0 = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        a = model.run(30, 150, seed=4)
        numba.set_num_threads(max(2, n0))
        b = model.run(30, 150, seed=4)
    finally:
        numba.set_num_threads(n0)
    np.testing.assert_array_equal(a.w2, b.w2)
    np.testing.assert_array_equal(a.w_hist, b.w_hist)
    assert not np.array_equal(a.w2, model.run(30, 150, seed=5).w2)


def test_a_realization_runs_on_the_callers_thread_count_in_its_worker(monkeypatch):
    """numba's thread count is per thread: the worker that runs a realization (so that a signal
    can stop it) must take the caller's, as the workflow sets it to the job's share of cores."""
    from granstat import qmodel

    seen = []
    monkeypatch.setattr(qmodel, "_run", lambda *args: seen.append(numba.get_num_threads()) or 0)
    n0 = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        QModel(lattice="2d").run(30, 100, seed=1, realizations=2)
    finally:
        numba.set_num_threads(n0)
    assert seen == [1, 1]


def test_an_interrupt_stops_a_realization_at_the_next_layer(ctrl_c_after):
    """Ctrl-C (from a timer thread, as a signal handler raises it in the main thread) while a
    realization of 2000 layers of 10^6 sites runs (~20 s) sets the stop flag, which the kernel
    reads at each layer: it returns with layers left unreached, and the interrupt propagates."""
    import threading

    from granstat import qmodel
    from granstat.interrupt import run_interruptibly

    layers, nsites, nbins = 2000, 1_000_000, 120
    model = QModel(lattice="2d")
    hist = [np.zeros((layers, nbins + 1), dtype=np.int64) for _ in range(2)]
    w2, qw2, total = np.zeros(layers), np.zeros(layers), np.zeros(layers)
    rho = np.zeros((layers, 3), dtype=np.int64)
    stop = np.zeros(1, dtype=np.int64)

    def realization(n_layers):
        return qmodel._run(0, 2, nsites, nsites, n_layers, np.zeros(layers), True, np.uint64(3), model.w_max,
                           model.qw_max, nbins, np.arange(layers), hist[0], hist[1], w2, qw2, total, rho, stop)

    assert run_interruptibly(lambda: realization(3), stop) == 0  # loaded: the interrupt comes mid-run
    ctrl_c_after(1.0)
    with pytest.raises(KeyboardInterrupt):
        run_interruptibly(lambda: realization(layers), stop)
    assert stop[0] == 1 and total[3] > 0 and total[-1] == 0
    assert not [t for t in threading.enumerate() if t.name == "granstat-kernel"]


def _relaxation_exponent(res, t_lo, t_hi, limit):
    w2, err = res.w2_mean()
    t = np.arange(w2.size)
    sel = (t >= t_lo) & (t <= t_hi)
    dev = np.abs(w2[sel] - limit)
    slope, _ = np.polyfit(np.log(t[sel]), np.log(dev), 1)
    return -slope


def test_top_down_relaxation_without_injection_follows_eq_pwrelax():
    # <w^2>(t) - limit ~ t^{-(d-1)/2}: exponent 1/2 in 2D and 1 in 3D
    r2 = QModel(lattice="2d", injection=False).run(200, 20000, seed=1, realizations=4)
    r3 = QModel(lattice="3d", injection=False).run(60, 200, seed=1, realizations=4)
    assert _relaxation_exponent(r2, 10, 200, 1.5) == pytest.approx(0.5, abs=0.12)
    assert _relaxation_exponent(r3, 5, 60, 4 / 3) == pytest.approx(1.0, abs=0.2)


def test_histograms_at_every_nth_depth_are_the_full_runs_rows_and_the_moments_are_unchanged(tmp_path):
    """``histogram_every = 7`` records P(w) and P(qw) at depths 0, 7, ..., 28 and the last, 29: the
    same counts as the run that histograms every depth, and the same bits of every moment, total
    and rho; a depth not histogrammed is refused by name, and the depths survive the file."""
    from granstat.io import read_qmodel, write_qmodel

    model = dict(lattice="3d", p=0.3, injection=True)
    full = QModel(**model).run(30, 40, seed=8, realizations=2)
    sparse = QModel(**model, histogram_every=7).run(30, 40, seed=8, realizations=2)
    depths = [0, 7, 14, 21, 28, 29]
    np.testing.assert_array_equal(sparse.histogram_depths, depths)
    np.testing.assert_array_equal(sparse.w_hist, full.w_hist[depths])
    np.testing.assert_array_equal(sparse.qw_hist, full.qw_hist[depths])
    assert sparse.w_hist.sum(axis=1).tolist() == [2 * 40 * 40] * len(depths)
    for name in ("w2", "qw2", "total", "rho_counts"):
        np.testing.assert_array_equal(getattr(sparse, name), getattr(full, name))
    np.testing.assert_array_equal(sparse.p_w(14), full.p_w(14))
    np.testing.assert_array_equal(sparse.p_qw(-1), full.p_qw(29))
    for layer in (3, 30, -31):
        with pytest.raises(ValueError, match=f"depth {layer} was not histogrammed"):
            sparse.p_w(layer)
    assert sparse.parameters()["histogram_every"] == 7 and full.parameters()["histogram_every"] == 1
    write_qmodel(tmp_path / "q.h5", sparse)
    back = read_qmodel(tmp_path / "q.h5")
    np.testing.assert_array_equal(back.histogram_depths, depths)
    np.testing.assert_array_equal(back.p_w(21), sparse.p_w(21))


def test_a_version_1_qmodel_file_has_a_histogram_row_per_depth(tmp_path):
    """Files written before the histograms could skip depths (format_version 1, no
    ``histogram_depths``) are read with one row per depth."""
    import h5py

    from granstat.io import read_qmodel, write_qmodel

    res = QModel(lattice="2d").run(12, 64, seed=2)
    write_qmodel(tmp_path / "q.h5", res)
    with h5py.File(tmp_path / "q.h5", "a") as f:
        del f["histogram_depths"]
        f.attrs["format_version"] = 1
    back = read_qmodel(tmp_path / "q.h5")
    np.testing.assert_array_equal(back.histogram_depths, np.arange(12))
    np.testing.assert_array_equal(back.p_w(5), res.p_w(5))


def test_bad_model_parameters():
    for every in (0, 2.5, True):
        with pytest.raises(ValueError, match="histogram_every"):
            QModel(histogram_every=every)
    with pytest.raises(ValueError, match="lattice"):
        QModel(lattice="hex")
    with pytest.raises(ValueError, match="p must be"):
        QModel(p=1.5)
    with pytest.raises(ValueError, match="three bonds"):
        QModel(lattice="2d", p=0.3)


def test_figures_and_tables_read_qmodel_results_without_numba(tmp_path):
    """The figure and table jobs (:mod:`granstat.plots`, :mod:`granstat.reproduction`) read q-model
    results through the numpy-only :mod:`granstat.qmodel_result`: in a fresh interpreter a file
    written here gives the same per-layer averages, and neither numba nor the q-model is loaded."""
    import subprocess
    import sys

    from granstat.io import write_qmodel

    res = QModel(lattice="2d3", p=0.3, injection=False).run(layers=20, size=256, seed=3, realizations=2)
    write_qmodel(tmp_path / "q.h5", res)
    code = ("import sys\nimport numpy as np\nimport granstat.plots, granstat.reproduction\n"
            "from granstat.io import read_qmodel\n"
            f"q = read_qmodel({str(tmp_path / 'q.h5')!r})\n"
            "np.save(sys.argv[1], np.concatenate([q.w2_mean()[0], q.rho(5), q.p_w(10)]))\n"
            "print([m for m in ('numba', 'granstat.qmodel', 'granstat.engine') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "there.npy")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
    here = np.concatenate([res.w2_mean()[0], res.rho(5), res.p_w(10)])
    np.testing.assert_array_equal(np.load(tmp_path / "there.npy"), here)

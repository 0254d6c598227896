"""Force-network analysis on hand-built packings with known answers, and on
engine packings (weights from above equal weights from below)."""

import numpy as np
import pytest

from granstat import units
from granstat.analysis import AnalysisConfig, ContactNetwork
from granstat.packing import Packing
from granstat.measurement import EnsembleMeasurement
from granstat.stats import Histogram, Samples
from granstat.wallforces import estimate_from_wall_forces


def _packing(position, radius, pairs, forces, wall, wall_force, width):
    position = np.asarray(position, float)
    radius = np.asarray(radius, float)
    return Packing(position=position, radius=radius, mass=np.asarray(units.mass_of_radius(radius)),
                   contact_pairs=np.asarray(pairs, np.int32).reshape(-1, 2),
                   contact_force=np.asarray(forces, float).reshape(-1, 2),
                   wall_particles=np.asarray(wall, np.int32), wall_force=np.asarray(wall_force, float),
                   width=float(width), attrs={"seed": 0})


def _hertz_contacts(position, radius, width):
    """Every overlapping pair with a Hertz force (geometry tests need positive forces)."""
    e_star = units.effective_modulus(1e-3)
    pairs, forces = [], []
    n = len(radius)
    for i in range(n):
        for j in range(i + 1, n):
            dx = position[j, 0] - position[i, 0]
            dx -= width * np.round(dx / width)
            dz = position[j, 1] - position[i, 1]
            d = np.hypot(dx, dz)
            delta = radius[i] + radius[j] - d
            if delta > 0:
                fn = units.hertz_force(delta, units.reduced_radius(radius[i], radius[j]), e_star)
                pairs.append((i, j))
                forces.append((-fn * dx / d, -fn * dz / d))
    return pairs, forces


def triangular_lattice(rows=6, cols=8, spacing=0.999):
    width = cols * spacing
    pos, rad = [], []
    for r in range(rows):
        for c in range(cols):
            pos.append(((c + 0.5 * (r % 2)) * spacing, 0.4995 + r * spacing * np.sqrt(3) / 2))
            rad.append(0.5)
    pos = np.array(pos)
    rad = np.array(rad)
    pairs, forces = _hertz_contacts(pos, rad, width)
    wall = np.flatnonzero(pos[:, 1] < rad)
    return _packing(pos, rad, pairs, forces, wall, np.ones(wall.size), width), rows, cols


def test_triangular_lattice_has_two_contacts_above_and_below():
    pk, rows, cols = triangular_lattice()
    net = ContactNetwork(intralayer_angle=20).compute(pk)
    row = np.round((pk.position[:, 1] - 0.4995) / (0.999 * np.sqrt(3) / 2)).astype(int)
    nc = net.n_above("angle")
    nb = net.n_below("angle")
    inner = (row > 0) & (row < rows - 1)
    assert np.all(nc[inner] == 2) and np.all(nb[inner] == 2)
    bottom = row == 0
    assert np.all(net.is_bottom == bottom)
    assert np.all(nc[bottom] == 2)
    assert np.all(nb[bottom] == 1)  # the wall
    assert np.all(nc[row == rows - 1] == 0)
    # layer-to-layer forces sit at pi/3 and 2 pi/3
    l2l = net.layer_to_layer("angle")
    assert l2l.sum() == 2 * cols
    np.testing.assert_allclose(np.sort(np.unique(np.round(net.angle[l2l], 6))), [np.pi / 3, 2 * np.pi / 3], atol=1e-6)
    # intralayer contacts are the horizontal ones: both rules agree at the bottom
    bottom_pairs = bottom[net.lower] & bottom[net.upper]
    assert np.array_equal(net.intralayer("topological"), bottom_pairs)
    assert np.array_equal(net.intralayer("angle") & bottom[net.lower], bottom_pairs)
    # without any exclusion the horizontal neighbours count as above or below
    assert np.any(net.n_above("none")[inner] > 2)


def single_column(n=5):
    pos = np.array([[2.0, 0.5 + k * 0.999] for k in range(n)])
    rad = np.full(n, 0.5)
    m = units.mass_of_radius(rad)
    pairs = [(k, k + 1) for k in range(n - 1)]
    # force on the lower particle k by k+1: the weight of everything above, downward
    forces = [(0.0, -m[k + 1:].sum()) for k in range(n - 1)]
    return _packing(pos, rad, pairs, forces, [0], [m.sum()], 4.0)


def test_single_column_weights_and_counts():
    pk = single_column(5)
    net = ContactNetwork().compute(pk)
    np.testing.assert_allclose(net.weights, [5, 4, 3, 2, 1])
    np.testing.assert_allclose(net.weights_from_below, net.weights)
    np.testing.assert_array_equal(net.n_above(), [1, 1, 1, 1, 0])
    np.testing.assert_array_equal(net.n_below(), [1, 1, 1, 1, 1])
    np.testing.assert_allclose(net.angle, np.pi / 2)
    np.testing.assert_allclose(net.force_z, net.force)


def test_particle_with_one_contact_at_45_degrees():
    r = 0.5
    pos = np.array([[1.0, 0.5], [1.0 + 0.999 / np.sqrt(2), 0.5 + 0.999 / np.sqrt(2)]])
    f = 3.0
    # force on 0 by 1 points from 1 to 0
    pk = _packing(pos, [r, r], [(0, 1)], [(-f / np.sqrt(2), -f / np.sqrt(2))], [0], [1 + f / np.sqrt(2)], 6.0)
    net = ContactNetwork().compute(pk)
    assert net.angle[0] == pytest.approx(np.pi / 4)
    assert net.force[0] == pytest.approx(f)
    assert net.force_z[0] == pytest.approx(f * np.sin(np.pi / 4))
    np.testing.assert_allclose(net.weights, [1 + f / np.sqrt(2), 1.0])
    np.testing.assert_array_equal(net.n_above(), [1, 0])
    # mirror image: the angle is pi - pi/4
    pos2 = pos.copy()
    pos2[1, 0] = 1.0 - 0.999 / np.sqrt(2)
    pk2 = _packing(pos2, [r, r], [(0, 1)], [(f / np.sqrt(2), -f / np.sqrt(2))], [0], [1.0], 6.0)
    assert ContactNetwork().compute(pk2).angle[0] == pytest.approx(3 * np.pi / 4)


def test_weights_from_above_equal_weights_from_below_in_engine_packings(small_packings):
    for pk in small_packings:
        net = ContactNetwork().compute(pk)
        np.testing.assert_allclose(net.weights, net.weights_from_below, atol=1e-4 * pk.mass.max())
        assert np.all(net.n_below() >= 1)  # every static particle rests on something


def test_slice_rescaling_gives_unit_mean_in_every_slice(small_packings):
    """w = W / <W>_slice and f = F / <F>_slice: the mean is exactly 1 in every occupied slice
    of every realization, and the measured bulk P(w), P(f) and bottom P(w) have mean 1."""
    from granstat.analysis import ContactNetwork, slice_rescale

    for pk in small_packings:
        net = ContactNetwork().compute(pk)
        for values, heights in ((net.weights, pk.position[:, 1]), (net.force, net.contact_height)):
            scaled, s = slice_rescale(values, heights, 64)
            for k in np.unique(s):
                assert scaled[s == k].mean() == pytest.approx(1.0, abs=1e-12)
    m = EnsembleMeasurement(AnalysisConfig(bulk=(2.0, 8.0))).accumulate(small_packings)
    for name, hist in (("w_bulk", m.weights.w_bulk), ("f_bulk", m.forces.f_bulk), ("w_bottom", m.weights.w_bottom)):
        h = hist.summed()
        mean = np.sum(h.counts * h.centers) / h.counts.sum()  # bin centres: exact to half a bin
        assert mean == pytest.approx(1.0, abs=0.5 * h.widths[0] + 0.01), name


def _assert_same(a, b):
    ra, rb = a.results(), b.results()
    assert ra.keys() == rb.keys()
    for k, v in ra.items():
        o = rb[k]
        if isinstance(v, Samples):  # sample rows, e.g. (f, phi) pairs: compare whole rows, in any order
            v, o = v.rows, o.rows
            np.testing.assert_array_equal(v[np.lexsort(v.T[::-1])], o[np.lexsort(o.T[::-1])])
        elif isinstance(v, Histogram):
            np.testing.assert_array_equal(v.counts, o.counts)
            np.testing.assert_array_equal(v.outside, o.outside)
            np.testing.assert_array_equal(v.counts_sq, o.counts_sq)
            np.testing.assert_array_equal(v.total_sq, o.total_sq)
            assert v.realizations == o.realizations
        else:
            np.testing.assert_array_equal(v.values, o.values)
            np.testing.assert_array_equal(v.index, o.index)
            np.testing.assert_array_equal(v.mean()[0], o.mean()[0])


def test_merge_is_exact(small_packings, tmp_path):
    indexed = list(enumerate(small_packings))
    whole = EnsembleMeasurement().accumulate(indexed)
    a = EnsembleMeasurement().accumulate(indexed[:1])
    b = EnsembleMeasurement().accumulate(indexed[1:])
    _assert_same(whole, a.merge(b))
    _assert_same(whole, b.merge(a))  # merge order does not matter either
    # and survives a save / load round trip
    a.save(tmp_path / "a.h5")
    _assert_same(a, EnsembleMeasurement.load(tmp_path / "a.h5"))
    with pytest.raises(ValueError, match="different analysis configs"):
        a.merge(EnsembleMeasurement(AnalysisConfig(intralayer_angle=30)))


def test_a_measurement_file_without_a_result_is_refused_unless_partial(small_packings, tmp_path):
    """A file written before an observable existed lacks its group: read as empty, that observable
    would come from no packing while ``realizations`` counts them all.  It is refused, naming the
    file and the result; read ``partial`` (compare-runs across versions), the result is empty and
    named in ``absent``, and such a measurement can be neither merged nor saved."""
    import h5py

    from granstat.io import FormatError

    m = EnsembleMeasurement().accumulate(small_packings[:2])
    m.save(tmp_path / "m.h5")
    with h5py.File(tmp_path / "m.h5", "a") as f:
        del f["phi_sorted_nc2"]
    with pytest.raises(FormatError, match=r"m\.h5: no phi_sorted_nc2 .*measure its packings again"):
        EnsembleMeasurement.load(tmp_path / "m.h5")
    part = EnsembleMeasurement.load(tmp_path / "m.h5", partial=True)
    assert part.absent == ("phi_sorted_nc2",) and part.sorted_angles.by_nc(2).total().sum() == 0
    _assert_same(m.forces, part.forces)
    assert EnsembleMeasurement.load(tmp_path / "m.h5", partial=True).realizations == 2
    with pytest.raises(ValueError, match="partially loaded"):
        part.merge(m)
    with pytest.raises(ValueError, match="partially loaded"):
        part.save(tmp_path / "again.h5")
    assert not (tmp_path / "again.h5").exists()


def test_the_analysis_loads_no_numba(small_packings, tmp_path):
    """What a measure job, the workflow's parse and the importers load (:mod:`granstat.packing`,
    :mod:`granstat.units`, the analysis, the measurement, the file formats, LAMMPS' decks) needs
    numpy alone, not numba (a second or more per process): a file of packings measured in a fresh
    interpreter loads neither numba nor the engine, and gives the measurement made here."""
    import subprocess
    import sys

    from granstat.io import read_packings, write_packings

    write_packings(tmp_path / "p.h5", list(enumerate(small_packings)))
    here = EnsembleMeasurement().accumulate(read_packings(tmp_path / "p.h5"))
    code = ("import sys\nimport granstat.importers, granstat.lammps, granstat.params\n"
            "from granstat.io import read_packings\nfrom granstat.measurement import EnsembleMeasurement\n"
            f"EnsembleMeasurement().accumulate(read_packings({str(tmp_path / 'p.h5')!r})).save({str(tmp_path / 'm.h5')!r})\n"
            "print([m for m in ('numba', 'granstat.engine', 'granstat.kernels', 'granstat.qmodel') if m in sys.modules])")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"
    there = EnsembleMeasurement.load(tmp_path / "m.h5")
    assert there.realizations == len(small_packings)
    _assert_same(here, there)


def test_error_of_a_summed_histogram_accounts_for_covarying_groups():
    """Two groups that always swap samples: each group fluctuates, their total never does."""
    h = Histogram.empty(np.array([0.0, 1.0]), (2,))
    for k in range(10):
        a = k % 2
        h.add_realization(np.full(4, 0.5), np.array([a, a, 1 - a, 1 - a]) if k < 5 else np.array([a] * 4))
    total = h.summed()
    assert total.counts[0] == 40
    dens, err = total.density()
    # realizations 0-4 put 4 samples in the bin, 5-9 as well: the total has no scatter
    assert err[0] == 0.0
    _, err_groups = h.density(h.total().sum())
    assert np.all(err_groups[:, 0] > 0)


def test_a_packing_whose_forces_do_not_balance_is_refused_not_measured(small_packings):
    """The weights (Eq. defweight) presuppose force balance.  The same packing with the other sign
    of ``contact_force`` (a writer's likeliest slip) has the same contacts, so every count would
    come out as before and every force and weight wrong: it is refused, naming the source and the
    realization; a residual within ``static_tolerance`` is measured."""
    import dataclasses

    from granstat.packing import NotStaticError, net_force_residual

    good = small_packings[0]
    flipped = dataclasses.replace(good, contact_force=-good.contact_force)
    assert net_force_residual(good).max() < 1e-6 < 1.0 < net_force_residual(flipped).max()
    with pytest.raises(NotStaticError, match=r"^p\.h5: realization 5: not static: worst force residual"):
        EnsembleMeasurement().accumulate([(5, flipped)], source="p.h5")
    m = EnsembleMeasurement().accumulate([(0, good)])
    assert m.realizations == 1
    # a small imbalance (a tenth of the tolerance, on one particle) is measured
    nudged = dataclasses.replace(good, wall_force=good.wall_force + np.r_[1e-4 * good.mass[good.wall_particles[0]]
                                                                          * units.GRAVITY, np.zeros(good.wall_force.size - 1)])
    assert 5e-5 < net_force_residual(nudged).max() < 1e-3
    EnsembleMeasurement().accumulate([nudged])
    EnsembleMeasurement(AnalysisConfig(static_tolerance=1e3)).accumulate([flipped])  # the tolerance decides
    with pytest.raises(ValueError, match="static_tolerance"):
        AnalysisConfig(static_tolerance=0.0)


def test_the_contacts_of_a_measured_packing_are_those_of_its_geometry(small_packings):
    """numpy's overlapping pairs (the analysis loads no numba) are the engine's own contacts, on
    engine packings and on a dense random gas across the periodic edge; a packing is measured only
    if every pair with a force touches and every overlap pushes (``contact_tolerance``): a file
    with half the period, or with diameters for radii, is refused, naming the worst pair."""
    import dataclasses

    from granstat import kernels
    from granstat.packing import GeometryError, check_contact_geometry, overlapping_pairs

    def engine_pairs(pos, r, w):
        cp, _ = kernels.contacts(np.ascontiguousarray(pos[:, 0]), np.ascontiguousarray(pos[:, 1]), r, 1.0, w)
        return cp[np.lexsort((cp[:, 1], cp[:, 0]))].astype(np.int64)

    rng = np.random.default_rng(3)
    for m in (0, 1, 2, 400):
        pos = np.column_stack([rng.uniform(0.0, 6.0, m), rng.uniform(0.0, 9.0, m)])
        r = rng.uniform(0.4, 0.6, m)
        got = overlapping_pairs(pos, r, 6.0)
        assert np.array_equal(got, engine_pairs(pos, r, 6.0) if m else np.zeros((0, 2), np.int64)), m
        if m == 400:
            assert got.shape[0] > 400 and np.any(np.abs(pos[got[:, 0], 0] - pos[got[:, 1], 0]) > 3.0)  # wrapped
    for pk in small_packings:
        assert np.array_equal(overlapping_pairs(pk.position, pk.radius, pk.width),
                              pk.contact_pairs[np.lexsort((pk.contact_pairs[:, 1], pk.contact_pairs[:, 0]))])
        check_contact_geometry(pk)
    pk = small_packings[0]
    with pytest.raises(GeometryError, match="overlap by .* with no force between them"):
        check_contact_geometry(dataclasses.replace(pk, radius=2 * pk.radius))
    with pytest.raises(GeometryError, match="overlap by"):
        check_contact_geometry(dataclasses.replace(pk, position=np.column_stack([pk.position[:, 0] % (pk.width / 2),
                                                                                  pk.position[:, 1]]),
                                                   width=pk.width / 2))
    with pytest.raises(GeometryError, match="have a contact force but are"):
        check_contact_geometry(dataclasses.replace(pk, radius=pk.radius / 1.03))
    check_contact_geometry(dataclasses.replace(pk, radius=pk.radius / 1.03), tolerance=0.05)
    with pytest.raises(GeometryError, match=r"^h\.h5: realization 2: particles"):
        EnsembleMeasurement().accumulate([(2, dataclasses.replace(pk, radius=2 * pk.radius))], source="h.h5")


def test_bad_analysis_config_names_the_key():
    with pytest.raises(ValueError, match="nc_rule_bottom"):
        AnalysisConfig(nc_rule_bottom="sideways")
    with pytest.raises(ValueError, match="frobnicate"):
        AnalysisConfig.from_dict({"frobnicate": 1})


def test_top_surface_of_a_flat_layer():
    pk, rows, cols = triangular_lattice(rows=4, cols=8)
    top = ContactNetwork().compute(pk).top_surface
    assert top == pytest.approx(0.4995 + 3 * 0.999 * np.sqrt(3) / 2, abs=1e-9)


def test_wall_force_estimator_recovers_a_known_mixture():
    """Eq. (pwdecomp) with known parts (own weight 0.02 <F_c>, P_{n_c} = Gamma(n_c)):
    rho_0 and P(0+) = rho_1 P_1(0) are recovered within 3 errors in any unit of
    force; rho_1 needs the true P_1(0)."""
    from granstat.wallforces import synthetic_mixture

    smp = synthetic_mixture([0.1, 0.4, 0.3, 0.2], 20000, np.random.default_rng(42))
    # units do not matter; 40 resamples (their errors' own accuracy is tested below) keep the suite fast
    est = estimate_from_wall_forces(smp.forces * 7.3, p1_zero=smp.p1_zero, bootstrap=40)
    assert est.rho0.determined and abs(est.rho0.value - 0.1) < 3 * est.rho0.error
    assert abs(est.p_zero.value - 0.4 * smp.p1_zero) < 3 * est.p_zero.error
    assert abs(est.rho1.value - 0.4) < 3 * est.rho1.error
    assert est.table_row and not est.unphysical


def test_the_wall_force_errors_are_the_spread_of_the_estimates_over_independent_samples():
    """Known truth: the bootstrap error of one sample is the standard deviation of the estimates
    over 20 independent samples of the same mixture (own weight 0.05 +- 0.02 <F_c>, 20000
    forces), for rho_0 and P(0+), within a factor 1.6 either way: the spread of 20 scatters by
    ~16 % and the bootstrap's by ~5 %, and P(0+)'s fit is only roughly a smooth function of the
    data (README, the wall-force estimator: here 0.99 for rho_0, 1.47 for P(0+)). rho_0 is
    unbiased to 3 errors of the mean of the 20."""
    from granstat.wallforces import synthetic_mixture

    rng = np.random.default_rng(2024)

    def sample():
        return synthetic_mixture([0.1, 0.4, 0.3, 0.2], 20000, rng, own_weight=0.05, own_weight_spread=0.02)

    fits = [estimate_from_wall_forces(sample().forces, bootstrap=2) for _ in range(20)]
    one = estimate_from_wall_forces(sample().forces)
    values = {name: np.array([getattr(f, name).value for f in fits]) for name in ("rho0", "p_zero")}
    for name, v in values.items():
        ratio = getattr(one, name).error / v.std(ddof=1)
        assert 1 / 1.6 < ratio < 1.6, (name, ratio)
    rho0 = values["rho0"]
    assert abs(rho0.mean() - 0.1) < 3 * rho0.std(ddof=1) / np.sqrt(rho0.size)
    with pytest.raises(ValueError, match="bootstrap must be >= 2"):
        estimate_from_wall_forces(sample().forces, bootstrap=1)


def test_wall_force_estimator_flags_what_it_cannot_know():
    """Known truth, pure exponential samples (rho_0 = 0, P(0+) = 1, no own weight: the paper's
    m g -> 0): no n_c = 0 peak stands clear of w = 0 (PEAK_RESOLUTION), so rho_0, P(0+) and rho_1
    are reported as not determined whatever P_1(0) is assumed (the bootstrap error of one such
    sample can be 0.03 where P(0+) spreads by 0.26 between samples: with the true P_1(0) = 1 it
    would pass as determined), and there is no Table I row; gamma = 1 is found."""
    for seed in range(4):
        forces = np.random.default_rng(seed).exponential(3.0, 20000)
        for p1 in (0.5, 1.0):
            est = estimate_from_wall_forces(forces, bootstrap=2, p1_zero=p1)
            assert not (est.rho0.determined or est.p_zero.determined or est.rho1.determined), (seed, p1)
            assert est.peak_position < 2.0 * est.peak_width and not est.table_row
            assert any(f.startswith("rho_0 and P(0+) not determined: no n_c = 0 peak resolved") for f in est.flags)
            report = est.report()
            assert "rho_0              not determined" in report and "P(0+)              not determined" in report
            assert est.gamma.value == pytest.approx(1.0, abs=3 * est.gamma.error)
    with pytest.raises(ValueError, match="at least 200"):
        estimate_from_wall_forces(np.ones(30))


def test_wall_forces_without_small_ones_determine_no_rho_0():
    """Forces all near their mean, or a sensor that records nothing below half of it: the small-w
    fit has no data (fewer than MIN_SMALL_W forces below w = 0.5), and rho_0 = 0 +- 0 from its
    starting point would be a number the data never gave.  A sample with the small forces cut
    away reports rho_0 and P(0+) as not determined, and so does one with a few forces left below
    w = 0.5, fitted without a peak (rho_0 on its bound); with them kept, the same sample's rho_0 is
    found (the truth 0.1)."""
    from granstat.wallforces import MIN_SMALL_W, synthetic_mixture

    sample = synthetic_mixture([0.1, 0.4, 0.3, 0.2], 5000, np.random.default_rng(3))
    w = sample.forces / sample.forces.mean()
    kept = estimate_from_wall_forces(sample.forces, bootstrap=10)
    assert kept.rho0.determined and kept.rho0.value == pytest.approx(0.1, abs=0.02)
    for forces in (np.full(300, 2.5), sample.forces[w > 1.0]):
        est = estimate_from_wall_forces(forces, bootstrap=10)
        assert not (est.rho0.determined or est.p_zero.determined or est.rho1.determined) and not est.table_row
        assert any(f.startswith("rho_0 and P(0+) not determined:") and f"the {MIN_SMALL_W} the small-w fit needs" in f
                   for f in est.flags)
        assert "rho_0              not determined   (no small-w fit)" in est.report()
    # cut at 0.6 of the mean, which the cut raises: a few hundred forces just below w = 0.5 are fitted
    # without a peak, in every resample; rho_0 = 0 +- 0 would pass as exact, and make a Table I row
    est = estimate_from_wall_forces(sample.forces[w > 0.6], bootstrap=10)
    assert est.rho0.value == 0.0 and est.rho0.error == 0.0
    assert not est.rho0.determined and not est.table_row
    assert any(f.startswith("rho_0 not determined: the fit, and every bootstrap resample, puts no weight") for f in est.flags)


def test_wall_force_estimator_finds_the_delta_peak_of_a_qmodel_bottom():
    """3D q-model, p_bottom = 0.9: rho_0 = (0.3)^3 exactly (Fig. 10 caption)."""
    from granstat.wallforces import qmodel_bottom_sample

    smp = qmodel_bottom_sample(0.3, 0.9, 40, 48, 2, seed=5)
    est = estimate_from_wall_forces(smp.forces, bootstrap=40)
    assert smp.rho[0] == pytest.approx(0.027)
    assert abs(est.rho0.value - 0.027) < 3 * est.rho0.error + 0.002


def _exponential_histogram(rng, scale: float, realizations: int = 200, samples: int = 400) -> Histogram:
    h = Histogram.empty(np.linspace(0.0, 4.0, 41))
    for _ in range(realizations):
        h.add_realization(rng.gamma(scale, 1.0 / scale, size=samples))
    return h


def test_the_plateau_ratio_is_the_peak_over_the_level_near_zero_and_not_determined_without_forces_there():
    """Known truth: P(f) = 4 f exp(-2 f) (mean 1) binned at 0.1, whose maximum in 0.3-1.2 is the
    bin 0.4-0.5 or 0.5-0.6 (their integrals differ by 0.1 %) and whose level in 0.1-0.2 is the
    bin 0.1-0.2: a ratio of 1.659; a sample without forces below 0.3 has no level near zero, and
    the ratio is NaN."""
    from scipy import stats as st

    from granstat.summary import plateau_ratio

    rng = np.random.default_rng(11)
    h = Histogram.empty(np.linspace(0.0, 4.0, 41))
    for _ in range(300):
        h.add_realization(rng.gamma(2.0, 0.5, size=400))
    law = st.gamma(2.0, scale=0.5)
    truth = (law.cdf(0.5) - law.cdf(0.4)) / (law.cdf(0.2) - law.cdf(0.1))
    got = plateau_ratio(h)
    assert 0 < got.err < 0.05
    assert abs(got.value - truth) < 3 * got.err
    gapped = Histogram.empty(np.linspace(0.0, 4.0, 41))
    for _ in range(5):
        gapped.add_realization(rng.uniform(0.5, 2.0, size=50))
    assert np.isnan(plateau_ratio(gapped).value) and np.isnan(plateau_ratio(gapped).err)


def test_histogram_chi2_is_about_one_per_bin_for_one_distribution_and_large_for_two():
    from granstat.stats import histogram_chi2

    rng = np.random.default_rng(7)
    a, b = _exponential_histogram(rng, 1.0), _exponential_histogram(rng, 1.0)
    chi2, dof = histogram_chi2(a, b)
    assert dof == 40
    assert 0.6 < chi2 / dof < 1.5  # chi2 with 40 dof: 1 +- 0.22
    chi2, dof = histogram_chi2(a, _exponential_histogram(rng, 1.2))  # Gamma(1.2): a 10 % change of shape
    assert chi2 / dof > 3.0
    with pytest.raises(ValueError, match="bin edges"):
        histogram_chi2(a, Histogram.empty(np.linspace(0.0, 5.0, 41)))


def test_the_error_of_a_shape_chi2_is_its_scatter_over_repeated_samples():
    """Known truth: 150 repetitions of two samples from one distribution and from two (a 10 %
    change of shape); the reported error of chi2/dof is its scatter in both cases (sqrt(2/dof)
    alone would be 2-3x too small for the two different ones)."""
    from granstat.summary import shape_chi2

    rng = np.random.default_rng(11)
    for shape_b, lo, hi in ((1.0, 0.8, 1.3), (1.2, 0.75, 1.33)):
        values, errors = [], []
        for _ in range(150):
            v = shape_chi2(_exponential_histogram(rng, 1.0, 60, 200), _exponential_histogram(rng, shape_b, 60, 200))
            values.append(v.value)
            errors.append(v.err)
        assert lo < np.mean(errors) / np.std(values) < hi
        if shape_b != 1.0:
            assert np.mean(values) > 2.0 and np.std(values) > 2.0 * np.sqrt(2.0 / 40)


def _batches_of_two_kinds(rng, shapes, p_second, n_batches=12, realizations=10, samples=200) -> list[Histogram]:
    """Batches of packings each of which is wholly of one kind or the other (every bin of a packing
    moves together, as a crystal with and without a defect)."""
    out = []
    for _ in range(n_batches):
        h = Histogram.empty(np.linspace(0.0, 4.0, 41))
        for _ in range(realizations):
            k = shapes[1] if rng.random() < p_second else shapes[0]
            h.add_realization(rng.gamma(k, 1.0 / k, size=samples))
        out.append(h)
    return out


def test_the_jackknife_error_of_a_shape_chi2_is_its_scatter_where_the_bins_co_vary():
    """Known truth: 80 repetitions of a chi2 reading between an ensemble of one distribution and
    one whose packings are each of one of two kinds; the jackknife over 12 batches per ensemble
    gives the reading's scatter over the repetitions, the noncentral-chi2 error about half of it."""
    from granstat.summary import JACKKNIFE_MIN_BATCHES, shape_chi2, shape_chi2_jackknife

    rng = np.random.default_rng(3)
    values, jackknife, noncentral = [], [], []
    for _ in range(80):
        a, b = _batches_of_two_kinds(rng, (1.0, 1.0), 0.0), _batches_of_two_kinds(rng, (1.3, 2.5), 0.5)
        v = shape_chi2_jackknife(b, a)
        merged_a, merged_b = a[0], b[0]
        for h in a[1:]:
            merged_a = merged_a.merge(h)
        for h in b[1:]:
            merged_b = merged_b.merge(h)
        whole = shape_chi2(merged_b, merged_a)
        assert v.value == whole.value  # the reading itself is that of the merged batches
        values.append(v.value)
        jackknife.append(v.err)
        noncentral.append(whole.err)
    scatter = np.std(values)
    assert 0.8 < np.mean(jackknife) / scatter < 1.3
    assert np.mean(noncentral) / scatter < 0.7
    with pytest.raises(ValueError, match="batches"):
        shape_chi2_jackknife(a[: JACKKNIFE_MIN_BATCHES - 1], b)


def test_compare_runs_gives_z_scores_and_flags_identical_values():
    import pandas as pd

    from granstat.reproduction import compare_runs

    a = pd.DataFrame({"key": ["x", "y", "q"], "quantity": ["x", "y", "q"], "reproduced": [1.0, 2.0, 4.0 / 3.0],
                      "std_error": [0.1, 0.2, 0.001]})
    b = pd.DataFrame({"key": ["y", "x", "q", "only_b"], "quantity": ["y", "x", "q", "o"],
                      "reproduced": [2.0 + 0.2 * np.sqrt(8.0), 1.3, 4.0 / 3.0, 0.0], "std_error": [0.2, 0.0, 0.001, 1.0]})
    df = compare_runs(a, b).set_index("key")
    assert list(df.index) == ["x", "y", "q"]
    assert df.loc["x", "z"] == pytest.approx(3.0)
    assert df.loc["y", "z"] == pytest.approx(2.0)
    assert df.loc["q", "identical"] and np.isnan(df.loc["q", "z"])


def test_one_network_computed_on_two_packings_gives_each_its_own_weights(small_packings):
    from granstat.analysis import ContactNetwork

    a, b = small_packings[0], small_packings[1]
    fresh_a = ContactNetwork().compute(a).weights.copy()
    fresh_b = ContactNetwork().compute(b).weights.copy()
    net = ContactNetwork()
    assert "not computed" in repr(net)
    net.compute(a)
    np.testing.assert_array_equal(net.weights, fresh_a)
    net.compute(b)
    np.testing.assert_array_equal(net.weights, fresh_b)
    np.testing.assert_array_equal(net.weights_from_below, ContactNetwork().compute(b).weights_from_below)
    assert net.top_surface == ContactNetwork().compute(b).top_surface
    assert f"particles={b.n}" in repr(net)


def test_wall_forces_are_the_weights_minus_the_intralayer_push_from_below(small_packings):
    """N_j = W_j - F_z from contacts below j, for every bottom particle (static balance)."""
    from granstat.analysis import ContactNetwork

    for pk in small_packings:
        net = ContactNetwork().compute(pk)
        from_below = np.bincount(net.upper, weights=net.force_z, minlength=pk.n)
        bottom = net.is_bottom
        np.testing.assert_allclose(net.wall_forces[bottom], (net.weights - from_below)[bottom], atol=1e-3)
        assert np.all(net.wall_forces[~bottom] == 0)

"""q-model throughput: site-updates per second, one thread and all cores.

Prints the 3D model with and without random connectivity (p = 0.3), on one
thread and on all cores, and on all cores with the histograms of P(w) and P(qw) at
every 10th depth only (``histogram_every = 10``, as the workflow's Fig. 12 runs),
against every depth, in interleaved pairs.  Each figure is measured ``repeats`` times,
interleaved, and the best and the median are printed: on a shared virtual
machine single runs scatter by up to a factor 1.5 (steal time), and the best
of several is the closest to what the code can do.

Usage: python bench/qmodel_throughput.py [L] [layers] [repeats]
"""

import statistics
import sys
import time

import numba

from granstat.qmodel import QModel


def rate(model: QModel, layers: int, size: int) -> float:
    t0 = time.perf_counter()
    model.run(layers, size, seed=1)
    return model.sites_per_layer(size) * layers / (time.perf_counter() - t0)


def main() -> None:
    size = int(sys.argv[1]) if len(sys.argv) > 1 else 512
    layers = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    cores = numba.config.NUMBA_NUM_THREADS
    print(f"3D q-model with injection, {size}x{size} sites per layer, {layers} layers, "
          f"{repeats} repeats, {cores} cores available")
    cases = [(p, threads) for p in (0.0, 0.3) for threads in (1, cores)] + [("sparse", cores)]
    models = {p: QModel(lattice="3d", p=p, injection=True) for p in (0.0, 0.3)}
    models["sparse"] = QModel(lattice="3d", p=0.0, injection=True, histogram_every=10)
    t0 = time.perf_counter()
    for model in models.values():
        model.run(3, 8, seed=0)  # compile (or load from the cache) outside the timing
    print(f"  compile/load: {time.perf_counter() - t0:.1f} s")
    rates = {case: [] for case in cases}
    for _ in range(repeats):
        for p, threads in cases:
            numba.set_num_threads(threads)
            rates[p, threads].append(rate(models[p], layers, size))
    numba.set_num_threads(cores)
    for p, threads in cases:
        r = rates[p, threads]
        name = "p=0.0 histograms every 10th depth" if p == "sparse" else f"p={p:.1f}"
        print(f"  {name} {threads} thread(s): best {max(r):.3g}, median {statistics.median(r):.3g} "
              f"site-updates/s ({max(r) / threads:.3g} per core)")
    for p in (0.0, 0.3):
        print(f"  p={p:.1f}: {cores} threads / 1 thread = x{max(rates[p, cores]) / max(rates[p, 1]):.2f} (best)")
    pairs = [a / b for a, b in zip(rates[0.0, cores], rates["sparse", cores])]
    print(f"  time with histograms every 10th depth / every depth, p=0.0, {cores} threads: median "
          f"{statistics.median(pairs):.3f} of {repeats} pairs ({min(pairs):.3f}-{max(pairs):.3f})")
    print(f"  p=0.3 / p=0.0 on 1 thread = {max(rates[0.3, 1]) / max(rates[0.0, 1]):.2f} (best)")


if __name__ == "__main__":
    main()

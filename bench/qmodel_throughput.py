"""q-model throughput: site-updates per second, one thread and all cores.

Prints the 3D model with and without random connectivity (p = 0.3), on one
thread and on all cores, and the ratio.  Usage: python bench/qmodel_throughput.py [L] [layers]
"""

import sys
import time

import numba

from granstat.qmodel import QModel


def rate(model: QModel, layers: int, size: int) -> float:
    model.run(3, 8, seed=0)  # compile outside the timing
    t0 = time.perf_counter()
    model.run(layers, size, seed=1)
    return model.sites_per_layer(size) * layers / (time.perf_counter() - t0)


def main() -> None:
    size = int(sys.argv[1]) if len(sys.argv) > 1 else 512
    layers = int(sys.argv[2]) if len(sys.argv) > 2 else 200
    cores = numba.config.NUMBA_NUM_THREADS
    print(f"3D q-model, {size}x{size} sites per layer, {layers} layers, {cores} cores available")
    for p in (0.0, 0.3):
        model = QModel(lattice="3d", p=p, injection=True)
        numba.set_num_threads(1)
        one = rate(model, layers, size)
        numba.set_num_threads(cores)
        many = rate(model, layers, size)
        print(f"  p={p:.1f}: {one:.3g} site-updates/s on 1 thread, {many:.3g} on {cores} threads "
              f"(x{many / one:.2f})")


if __name__ == "__main__":
    main()

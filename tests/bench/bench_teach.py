"""Training time of the default synthesised data set: the full K sweep (1..10) with the final fit, and
K = 5 alone (median of 3 runs each). Writes JSON to the path given."""

import statistics
import sys
import time

from varimp_tools import demonstrations, strict_json, training


def timed(fn, runs=3):
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def main():
    X = training.dataset(demonstrations.synthesise())

    def sweep_and_fit():
        curve = training.sweep(X, 10, show_progress=False)
        training.fit(X, training.choose_k(curve))

    r = dict(
        benchmark="teach",
        samples=int(len(X)),
        sweep_k1_to_10_and_fit_s=timed(sweep_and_fit),
        k5_fit_s=timed(lambda: training.fit(X, 5)),
    )
    strict_json.write(sys.argv[1], r)
    print(
        f"teach: {r['samples']} samples; K sweep 1..10 + fit {r['sweep_k1_to_10_and_fit_s']:.2f} s, "
        f"K = 5 alone {r['k5_fit_s']:.3f} s"
    )


if __name__ == "__main__":
    main()

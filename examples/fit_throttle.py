"""Fit the bundled engine's throttle sweep from a notebook (or as a script), look at the
fit, and plot it with matplotlib when that is installed.

    PYTHONPATH=build/release/python python3 examples/fit_throttle.py [--plot out.png]
"""

import argparse
import os

import numpy as np

import mvemcal

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
DATA = os.path.join(ROOT, "datasets", "reference-engine")
ENGINE = os.path.join(DATA, "engine.json")
SWEEP = os.path.join(DATA, "throttle_sweep.csv")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--form", default="g.poly3*f.hendricks")
    parser.add_argument("--plot", help="PNG to draw the fit into (needs matplotlib)")
    args = parser.parse_args()

    log = mvemcal.read_log(SWEEP, engine=ENGINE)  # SI: rad, Pa, kg/s
    fit = mvemcal.fit("throttle", SWEEP, ENGINE, form=args.form)
    print(fit)
    for p in fit.parameters:
        se = p["std_error"]
        print(f"  {p['name']:>8} = {p['value']:.6g}" + (f" +/- {se:.2g}" if se else "") +
              f" {p['unit']}")
    print(f"  RMSE {fit.statistics['rmse']:.3g}, R^2 {fit.statistics['r2']:.6f}")

    angle = np.degrees(np.asarray(log["throttle_angle"]))
    ratio = np.asarray(log["manifold_pressure"]) / np.asarray(log["ambient_pressure"])
    measured = np.asarray(log["air_mass_flow"]) * 1e3
    predicted = fit.predict(log) * 1e3
    use = ratio < 0.9
    print(f"  median |error| below Pm/P0 = 0.9: "
          f"{np.median(np.abs(predicted[use] / measured[use] - 1)) * 100:.2f} %")

    if args.plot:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: no plot")
            return
        fig, ax = plt.subplots(figsize=(7, 4.5))
        sc = ax.scatter(angle, measured, c=ratio, s=12, label="measured")
        order = np.argsort(angle)
        ax.plot(angle[order], predicted[order], ".", ms=3, color="k", label=f"fit {fit.form}")
        ax.set_xlabel("throttle angle [deg]")
        ax.set_ylabel("air mass flow [g/s]")
        fig.colorbar(sc, label="Pm/P0 [-]")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()

"""The planner and the three reactive baselines on one scenario, side by side in one figure.

Every method runs through the same loop, :func:`planner.simulate`, from the same initial
state with the same k-NN neighbourhoods, limits and metrics: the planner as a planning
controller, the baselines (:mod:`planner.baselines`) stepped with an exact zero-order hold.

    python examples/baselines.py --out out      # writes out/baselines.png
"""

from __future__ import annotations

import numpy as np
from _common import arguments, pyplot

from planner import FlockConfig, simulate
from planner.baselines import CBFQP, OlfatiSaber, Reynolds


def main() -> None:
    args = arguments(__doc__.splitlines()[0])
    n, duration = (8, 2.0) if args.small else (30, 10.0)
    config = FlockConfig(n=n, k=min(6, n - 1), R=0.25, D=1.5, alpha=10.0, v_max=2.0,
                         u_max=5.0, horizon=2.0, replan_period=0.5, duration=duration, seed=0)
    controllers = {"planner": None, "Reynolds": Reynolds.from_config(config),
                   "Olfati-Saber": OlfatiSaber.from_config(config),
                   "CBF-QP": CBFQP.from_config(config)}
    metrics = {}
    for name, controller in controllers.items():
        m = simulate(config, controller=controller).metrics
        metrics[name] = m
        print(f"{name:13s} collisions {m['collisions']:3d}, smallest distance "
              f"{m['min_distance'] / (2 * config.R):.3f} x 2R, final polarization "
              f"{m['final_polarization']:.3f}, largest g {m['max_g']:+.3f}, "
              f"energy per boid {np.mean(m['energy_per_boid']):.3f}")

    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.5))
    fig.subplots_adjust(wspace=0.35)
    for name, m in metrics.items():
        axes[0].plot(m["times"], np.asarray(m["nearest_distance"]) / (2 * config.R), label=name)
        axes[1].plot(m["times"], m["polarization"], label=name)
        axes[2].plot(m["times"], m["largest_g"], label=name)
    axes[0].axhline(1.0, color="k", ls=":")
    axes[0].set(xlabel="t (s)", ylabel="nearest distance / 2R")
    axes[1].set(xlabel="t (s)", ylabel="polarization")
    axes[2].axhline(0.0, color="k", ls=":")
    axes[2].set(xlabel="t (s)", ylabel="largest g = |p - c|² - D²")
    axes[0].legend(fontsize="small")
    path = args.out / "baselines.png"
    fig.savefig(path, dpi=80, bbox_inches="tight")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

"""Fixed topology: the paper's free terminal state against a centre-velocity terminal state.

With ``topology="fixed"`` every boid keeps the neighbourhood of t = 0 (the setting of the
paper's Theorem 2). ``terminal="free"`` is Problem 1 as in the paper; with
``terminal="centre-velocity"`` every plan ends at the velocity the boid predicts for its
neighbourhood centre, a consensus step, and the velocities agree much sooner.

    python examples/consensus.py --out out      # writes out/consensus.png
"""

from __future__ import annotations

import numpy as np
from _common import arguments, pyplot

from planner import FlockConfig, simulate


def main() -> None:
    args = arguments(__doc__.splitlines()[0])
    n, duration = (8, 3.0) if args.small else (20, 15.0)
    runs = {}
    for terminal in ("free", "centre-velocity"):
        config = FlockConfig(n=n, k=4, R=0.25, D=1.5, alpha=10.0, v_max=2.0, u_max=5.0,
                             horizon=2.0, replan_period=0.5, duration=duration,
                             topology="fixed", terminal=terminal, seed=1,
                             heading_spread=1.0, speed_spread=0.5)
        result = simulate(config)
        m = result.metrics
        runs[terminal] = m
        print(f"terminal={terminal:15s} final polarization {m['final_polarization']:.3f}, "
              f"final velocity dispersion {m['velocity_dispersion'][-1]:.3f} m/s, "
              f"collisions {m['collisions']}, energy per boid {np.mean(m['energy_per_boid']):.3f}")

    plt = pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.5))
    for terminal, m in runs.items():
        ax.plot(m["times"], m["polarization"], label=terminal)
        bx.plot(m["times"], m["velocity_dispersion"], label=terminal)
    ax.set(xlabel="t (s)", ylabel="polarization")
    bx.set(xlabel="t (s)", ylabel="velocity dispersion (m/s)")
    ax.legend()
    path = args.out / "consensus.png"
    fig.savefig(path, dpi=80, bbox_inches="tight")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

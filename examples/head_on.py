"""Two groups of boids meet head-on; the planner keeps every pair at least 2R apart.

    python examples/head_on.py --out out      # writes out/head_on.png
"""

from __future__ import annotations

import numpy as np
from _common import arguments

from planner import FlockConfig, simulate
from planner.plotting import plot_trajectories


def groups(per_group: int, gap: float, spacing: float, speed: float):
    """Two columns of ``per_group`` boids, ``gap`` apart, flying at each other."""
    rows = (np.arange(per_group) - (per_group - 1) / 2) * spacing
    left = np.column_stack([np.full(per_group, -gap / 2), rows])
    right = np.column_stack([np.full(per_group, gap / 2), rows + spacing / 2])
    positions = np.vstack([left, right])
    velocities = np.vstack([np.tile([speed, 0.0], (per_group, 1)),
                            np.tile([-speed, 0.0], (per_group, 1))])
    return positions, velocities


def main() -> None:
    args = arguments(__doc__.splitlines()[0])
    per_group = 3 if args.small else 6
    R = 0.25
    initial = groups(per_group, gap=4.0, spacing=4 * R, speed=1.0)
    config = FlockConfig(n=2 * per_group, k=per_group - 1, R=R, D=1.5, alpha=10.0,
                         v_max=2.0, u_max=5.0, horizon=2.0, replan_period=0.5,
                         duration=3.0 if args.small else 6.0, initial=initial)
    result = simulate(config)
    m = result.metrics
    print(f"{config.n} boids, {config.duration:g} s: collisions {m['collisions']}, "
          f"smallest distance {m['min_distance'] / (2 * R):.3f} x 2R "
          f"at t = {m['min_distance_time']:.2f} s")
    print(f"{len(result.events_of('replan'))} replans")
    path = args.out / "head_on.png"
    plot_trajectories(result, path)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

"""A flock in three dimensions: the planner and the simulation work in any dimension d.

Positions and velocities are arrays of shape (N, d); the seeded initial flock of
:func:`planner.initial_flock` is planar, so a 3-D start is given as ``initial=(p, v)``.
The figures of :mod:`planner.plotting` show a 3-D flock projected onto the x-y plane; this
example prints the metrics.

    python examples/flock_3d.py
"""

from __future__ import annotations

import numpy as np
from _common import arguments

from planner import FlockConfig, simulate


def cube_flock(side: int, spacing: float, seed: int):
    """``side**3`` boids on a jittered cubic grid, heading roughly along +x at 1 m/s."""
    rng = np.random.default_rng(seed)
    axis = np.arange(side) * spacing
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    positions = grid - grid.mean(axis=0) + rng.uniform(-0.1, 0.1, grid.shape) * spacing
    velocities = np.array([1.0, 0.0, 0.0]) + rng.uniform(-0.3, 0.3, grid.shape)
    return positions, velocities


def main() -> None:
    args = arguments(__doc__.splitlines()[0])
    side, duration = (2, 2.0) if args.small else (3, 10.0)
    R = 0.25
    initial = cube_flock(side, spacing=4 * R, seed=0)
    config = FlockConfig(n=side**3, k=min(6, side**3 - 1), R=R, D=1.5, alpha=10.0,
                         v_max=2.0, u_max=5.0, horizon=2.0, replan_period=0.5,
                         duration=duration, initial=initial)
    result = simulate(config)
    m = result.metrics
    print(f"{config.n} boids in 3-D, positions {result.positions.shape} (samples, N, d)")
    print(f"collisions {m['collisions']}, smallest distance "
          f"{m['min_distance'] / (2 * R):.3f} x 2R, final polarization "
          f"{m['final_polarization']:.3f}, largest g {m['max_g']:+.3f}")
    centroid = result.positions[-1].mean(axis=0)
    print("centroid at the end:", np.round(centroid, 2))


if __name__ == "__main__":
    main()

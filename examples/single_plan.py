"""One boid plans against a coasting centre and a head-on neighbour; the plan and its figure.

    python examples/single_plan.py --out out      # writes out/single_plan.png
"""

from __future__ import annotations

import numpy as np
from _common import arguments, pyplot

from planner import Params, plan
from primitives import Trajectory


def main() -> None:
    args = arguments(__doc__.splitlines()[0])
    params = Params(R=0.25, D=1.0, k=6, alpha=10.0, horizon=3.0)
    # The predicted neighbourhood centre coasts east; a neighbour comes the other way.
    centre = Trajectory.coast(0.0, 3.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
    neighbour = Trajectory.coast(0.0, 3.0, p0=[3.0, 0.3], v0=[-0.5, 0.0])
    result = plan([0.5, 0.0], [0.0, 0.5], t0=0.0, centre=centre, params=params,
                  neighbours=[neighbour])
    print(f"status {result.status}, arcs {result.kinds}, energy {result.energy:.4f}")
    worst = result.max_constraint
    # g = |p - c|^2 - D^2 <= 0 and |p - p_j|^2 - 4R^2 >= 0 along the plan, found exactly
    print(f"largest g {worst.task:+.1e} m^2, smallest safety margin {worst.safety:+.1e} m^2")

    t = np.linspace(0.0, params.horizon, 121 if args.small else 601)
    p, c, q = result.trajectory.position(t), centre.position(t), neighbour.position(t)
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    ax.plot(c[:, 0], c[:, 1], "k--", label="centre c(t)")
    ax.plot(q[:, 0], q[:, 1], "r-", label="neighbour")
    ax.plot(p[:, 0], p[:, 1], "b-", label="plan p(t)")
    for s in np.linspace(0, len(t) - 1, 4).astype(int):
        ax.add_patch(plt.Circle(c[s], params.D, fill=False, color="0.7"))
    ax.set_aspect("equal")
    ax.legend(loc="lower left", fontsize="small")
    bx.plot(t, np.linalg.norm(p - c, axis=1), label="|p - c|")
    bx.plot(t, np.linalg.norm(p - q, axis=1), label="|p - p_j|")
    bx.axhline(params.D, color="b", ls=":", label="D")
    bx.axhline(2 * params.R, color="r", ls=":", label="2R")
    bx.set_xlabel("t (s)")
    bx.legend()
    path = args.out / "single_plan.png"
    fig.savefig(path, dpi=80)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

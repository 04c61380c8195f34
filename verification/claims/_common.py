"""Helpers shared by the claim modules."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..cases import SwitchScene
from ..switching import Switch, knn_schedule, switches
from ..tolerances import JUMP_ATOL, JUMP_RTOL


def scene_scale(scene: SwitchScene) -> float:
    """Largest coordinate or velocity in a scene (the scale of the jump tolerance)."""
    vals = [np.max(np.abs(m.position(m.t0))) for m in scene.motions]
    vals += [np.max(np.abs(m.velocity(m.t0))) for m in scene.motions]
    return float(max(vals))


def jump_tol(scale: float) -> float:
    return JUMP_ATOL + JUMP_RTOL * scale


def scene_switches(scene: SwitchScene) -> list[Switch]:
    """The switches of the scene's boid found by the exact k-NN schedule."""
    sched = knn_schedule(scene.motions, scene.boid, scene.k)
    return switches(scene.motions, sched)


def constructed_switch(scene: SwitchScene, found: list[Switch]) -> Switch:
    """The switch a constructed scene placed at ``t_switch`` (a strategy bug if missing)."""
    for sw in found:
        if (abs(sw.time - scene.t_switch) <= 1e-9 and sw.leaving == scene.leaving
                and sw.entering == scene.entering):
            return sw
    raise AssertionError(f"the {scene.kind} construction did not produce its switch "
                         f"O={scene.leaving}, P={scene.entering} at t={scene.t_switch}: "
                         f"found {[(s.time, s.leaving, s.entering) for s in found]}")


def vec(x: ArrayLike) -> list[float]:
    return [float(v) for v in np.asarray(x).ravel()]

"""The decentralised flock: configuration, the loop, predictions and controllers,
neighbourhoods, the plan store and the result.

* :mod:`planner.flock.config` -- :class:`~planner.flock.config.FlockConfig` and the seeded
  initial flock;
* :mod:`planner.flock.loop` -- :func:`~planner.flock.loop.simulate`: the decentralised MPC
  loop and the reactive loop;
* :mod:`planner.flock.planning` -- the MPC engine: predictions, replans in colour batches,
  horizon checks, predicted violations;
* :mod:`planner.flock.recording` -- samples, sensing, the event log and the progress bar;
* :mod:`planner.flock.workers` -- plans of one batch made in worker processes;
* :mod:`planner.flock.controllers` -- what the loop calls: the hybrid planner and the
  controller protocols;
* :mod:`planner.flock.neighbourhoods` -- k-NN neighbourhoods, centres and switches;
* :mod:`planner.flock.store` -- every boid's latest plan as padded polynomial pieces;
* :mod:`planner.flock.result` -- :class:`~planner.flock.result.FlockResult` and events.

The public names are re-exported by :mod:`planner`.
"""

__all__: list[str] = []

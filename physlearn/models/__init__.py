"""Neural models of the world and what builds them.

- :mod:`~physlearn.models.lstm`: the dissertation's LSTM predictors, *additive* (predicts the change from the
  last frame) and *direct* (predicts the frame), and the weighted loss every predictor is trained on;
- :mod:`~physlearn.models.relational`: the relational predictor, an interaction network over the pucks;
- :mod:`~physlearn.models.config` and :mod:`~physlearn.models.factory`: the architecture config, the predictor it
  names, and checkpoints;
- :mod:`~physlearn.models.baselines`, :mod:`~physlearn.models.oracle`: the reference predictors (infinite
  inertia, constant velocity, another trial's frame; the simulator given the true setup);
- :mod:`~physlearn.models.open_loop`, :mod:`~physlearn.models.world_latent`: open-loop rollouts of a predictor, and the
  world latent a conditioned model is given.
"""

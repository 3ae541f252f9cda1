"""The world inferred online: from the frames of a world seen so far, its latent z and the judgements z gives.

Every way of inferring a world is a :class:`~physlearn.inference.base.WorldInference` (reset, observe frames, read
``z``, ``uncertainty()`` and ``judgement()``), so rewards and measures use them alike:

* :class:`~physlearn.inference.gradient.GradientInference`: gradient steps on z against the recent frames' loss,
  the network frozen (``adapt: world``) or trained on too (``adapt: world+network``);
* :class:`~physlearn.inference.learned_observer.LearnedObserver`: the posterior over the 3,645 setups with the
  conditioned model as the likelihood;
* :class:`~physlearn.inference.segments.SegmentObserver`: that posterior through people's perceptual noise, scored on
  free-step rollouts of 30-frame segments as the ideal observer scores its replays;
* :class:`~physlearn.inference.ideal.IdealObserverInference`: the ideal observer (the simulator as the
  likelihood, :mod:`physlearn.observer`) behind the same interface, for scoring beside them.

:func:`~physlearn.inference.factory.build_inference` makes the one an :class:`~physlearn.inference.config.
InferenceConfig` names.
"""

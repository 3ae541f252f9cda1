"""Pictures of the pucks world: one frame as an image (:mod:`.render`) and trajectories as videos (:mod:`.video`)."""

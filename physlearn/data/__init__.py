"""Trial data: the random interactor, generation on Ray, shards with a manifest, windowed samples."""

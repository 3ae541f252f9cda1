"""Neural models: the world predictor (Additive and Direct LSTMs), its weighted loss and baselines."""

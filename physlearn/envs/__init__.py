"""Gymnasium environments over the batched simulator, and the agent's extrinsic rewards."""

"""Optimizers with an ask/tell interface over a whole swarm at once."""

"""Policies: the map from a particle's flat weight vector to every agent's actions."""

"""Keeping a run directory honest: lock and snapshot, checkpoints, atomic writes,
signals, and size limits checked before anything is allocated."""

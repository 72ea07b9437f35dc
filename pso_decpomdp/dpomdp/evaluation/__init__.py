"""Evaluation kernels for finite Dec-POMDPs: exact, depth-first and Monte Carlo values
of deterministic joint policies, controller (FSC) values, and the plain-loop
references the tests check them against."""

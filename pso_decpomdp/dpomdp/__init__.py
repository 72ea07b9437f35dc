"""Finite Dec-POMDPs from MADP ``.dpomdp`` files: the model layer (model, parser,
arrays, histories); the evaluation kernels are in ``evaluation/``."""

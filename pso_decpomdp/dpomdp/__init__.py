"""Finite Dec-POMDPs from MADP ``.dpomdp`` files: model, loader, exact evaluation."""

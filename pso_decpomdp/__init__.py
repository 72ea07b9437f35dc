"""decpomdp-pso: PSO over decentralized feed-forward policies for Dec-POMDPs.

Mazurowski & Zurada, "Solving Multi-agent Control Problems Using Particle Swarm
Optimization", IEEE Swarm Intelligence Symposium 2007.
"""

__version__ = "0.1.0"

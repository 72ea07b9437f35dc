"""OpenAI evolution strategies over network weights (Salimans et al. 2017).

One generation, with mean theta, noise std sigma and half = n_particles / 2 pairs::

    eps_k ~ N(0, I)                                     k = 1 .. half
    candidates: theta + sigma eps_k, theta - sigma eps_k (antithetic pairs)
    r = centred ranks of the 2 half fitness values, in [-0.5, 0.5]
    g = sum_k (r+_k - r-_k) eps_k / (2 half)            ascent direction
    theta <- Adam(theta, -g + weight_decay theta)       a step on the loss

as in Salimans et al.'s code (openai/evolution-strategies-starter): ranks rather than
returns (invariant to the return's scale and robust to outliers), the gradient not
divided by sigma (Adam's step is scale-free), L2 weight decay added to the loss
gradient. Ties rank by position (a stable sort), so the update is deterministic.
With ``evaluate_center`` each batch also carries theta itself as its last row: it
never enters the update, but it is the policy ES is converging to and so the natural
candidate for the trial's best. Fitness is maximized. ``generation_reference`` is the
plain loop the tests hold one vectorized generation to.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pso_decpomdp.optimizers.base import (
    FLOAT,
    Optimizer,
    check_positive,
    keep_best,
    tell_last,
)


@dataclass(frozen=True)
class ESState:
    """An ES run: the mean, Adam's moments and step count, the last noise."""

    mean: np.ndarray
    adam_m: np.ndarray
    adam_v: np.ndarray
    adam_t: int
    noise: np.ndarray  # (half, D) eps of the batch last asked for
    best_position: np.ndarray
    best_fitness: float
    iteration: int


def centered_ranks(fitness: np.ndarray) -> np.ndarray:
    """Ranks 0..n-1 scaled to [-0.5, 0.5] (ties: the earlier row ranks lower)."""
    n = len(fitness)
    ranks = np.empty(n)
    ranks[np.argsort(fitness, kind="stable")] = np.arange(n)
    return ranks / (n - 1) - 0.5 if n > 1 else np.zeros(n)


def adam_step(theta, m, v, t, gradient, learning_rate, beta1, beta2, epsilon):
    """One Adam step on a loss gradient: (theta, m, v) after step t (1-based)."""
    m = beta1 * m + (1 - beta1) * gradient
    v = beta2 * v + (1 - beta2) * gradient * gradient
    a = learning_rate * np.sqrt(1 - beta2**t) / (1 - beta1**t)
    return theta - a * m / (np.sqrt(v) + epsilon), m, v


def generation_reference(theta, m, v, t, noise, fitness, es: EvolutionStrategies):
    """One tell, as loops over pairs and coordinates: (theta, m, v) after it.

    ``fitness`` is (2 half,): the + rows, then the - rows (the centre's row left out).
    """
    half, dims = len(noise), len(theta)
    n = 2 * half
    ranks = [0.0] * n
    for i in range(n):  # rank = rows below, plus equal rows before (a stable sort)
        below = sum(1 for j in range(n) if fitness[j] < fitness[i])
        before = sum(1 for j in range(i) if fitness[j] == fitness[i])
        ranks[i] = (below + before) / (n - 1) - 0.5
    new_theta, new_m, new_v = np.zeros(dims), np.zeros(dims), np.zeros(dims)
    t = t + 1
    for d in range(dims):
        g = 0.0
        for k in range(half):
            g += (ranks[k] - ranks[half + k]) * noise[k][d]
        g = g / n
        loss_gradient = -g + es.weight_decay * theta[d]
        md = es.beta1 * m[d] + (1 - es.beta1) * loss_gradient
        vd = es.beta2 * v[d] + (1 - es.beta2) * loss_gradient**2
        a = es.learning_rate * (1 - es.beta2**t) ** 0.5 / (1 - es.beta1**t)
        new_theta[d] = theta[d] - a * md / (vd**0.5 + es.epsilon)
        new_m[d], new_v[d] = md, vd
    return new_theta, new_m, new_v


@dataclass(frozen=True)
class EvolutionStrategies(Optimizer):
    """OpenAI-ES hyperparameters, fixed for a run.

    Args:
        n_particles: perturbations per generation (even: antithetic pairs).
        sigma: noise standard deviation of the perturbations.
        learning_rate: Adam's step size.
        beta1, beta2, epsilon: Adam's moment decays and its denominator floor.
        weight_decay: L2 coefficient added to the loss gradient.
        init_position: the initial mean is U(-a, a) per coordinate.
        evaluate_center: also evaluate the mean each generation (one more row).
    """

    display_name = "OpenAI-ES"
    takes_n_particles = True  # the population: the run's n_particles
    population_keys = ("n_particles",)

    n_particles: int
    sigma: float = 0.1
    learning_rate: float = 0.03
    beta1: float = 0.9
    beta2: float = 0.999
    epsilon: float = 1e-8
    weight_decay: float = 0.005
    init_position: float = 0.1
    evaluate_center: bool = True

    def __post_init__(self) -> None:
        check_positive("n_particles", self.n_particles, integer=True)
        if self.n_particles < 2 or self.n_particles % 2:
            raise ValueError(
                f"n_particles must be even and >= 2 for antithetic pairs, got "
                f"{self.n_particles}"
            )
        for name in ("sigma", "learning_rate", "epsilon", "init_position"):
            check_positive(name, getattr(self, name))
        for name in ("beta1", "beta2"):
            value = getattr(self, name)
            if not 0 <= value < 1:
                raise ValueError(f"{name} must be in [0, 1), got {value!r}")
        if not self.weight_decay >= 0:
            raise ValueError(f"weight_decay must be >= 0, got {self.weight_decay!r}")

    @property
    def half(self) -> int:
        return self.n_particles // 2

    def largest_batch(self, n_params: int) -> int:
        return self.n_particles + int(self.evaluate_center)

    def memory_estimate(self, n_params: int) -> float:
        """Noise, the candidate batch and its copy in the runner, Adam's vectors."""
        return FLOAT * (self.half + 2 * self.largest_batch(n_params) + 4) * n_params

    def init(self, n_params: int, rng: np.random.Generator) -> ESState:
        mean = rng.uniform(-self.init_position, self.init_position, n_params)
        zeros = np.zeros(n_params)
        return ESState(mean, zeros, zeros, 0, np.zeros((0, n_params)),
                       mean.copy(), -np.inf, 0)

    def ask(
        self, state: ESState, rng: np.random.Generator
    ) -> tuple[np.ndarray, ESState]:
        noise = rng.standard_normal((self.half, len(state.mean)))  # (half, D)
        step = self.sigma * noise
        rows = [state.mean + step, state.mean - step]
        if self.evaluate_center:
            rows.append(state.mean[None])
        return np.concatenate(rows), replace(state, noise=noise)

    def tell(
        self, state: ESState, candidates: np.ndarray, fitness: np.ndarray
    ) -> ESState:
        if len(candidates) < self.largest_batch(len(state.mean)):
            return tell_last(state, candidates, fitness)  # cut by the budget
        ranks = centered_ranks(fitness[: self.n_particles])
        weights = ranks[: self.half] - ranks[self.half :]  # (half,)
        gradient = weights @ state.noise / self.n_particles  # (D,) ascent
        loss_gradient = -gradient + self.weight_decay * state.mean
        t = state.adam_t + 1
        mean, m, v = adam_step(state.mean, state.adam_m, state.adam_v, t,
                               loss_gradient, self.learning_rate, self.beta1,
                               self.beta2, self.epsilon)
        state = replace(state, mean=mean, adam_m=m, adam_v=v, adam_t=t,
                        iteration=state.iteration + 1)
        return keep_best(state, candidates, fitness)

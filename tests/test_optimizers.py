import numpy as np
import pytest

from pso_decpomdp.optimizers.pso import PSO
from pso_decpomdp.optimizers.pso_kernel import pso_move
from pso_decpomdp.optimizers.random_search import RandomSearch
from pso_decpomdp.optimizers.reference import pso_step_reference, ring_best_reference
from pso_decpomdp.optimizers.topologies import ring_best

OPTIMIZERS = {
    "pso": lambda: PSO(n_particles=8, w=0.7, c1=1.5, c2=1.5),
    "pso_ring": lambda: PSO(n_particles=8, topology="ring", ring_radius=2),
    "pso_clamped": lambda: PSO(n_particles=8, velocity_clamp=0.05, position_bound=1.2),
    "random": lambda: RandomSearch(n_particles=8),
}


def sphere_fitness(x):
    return -np.sum((x - 0.3) ** 2, axis=1)


def test_vectorized_step_equals_loop_on_identical_draws(rng):
    shape = (9, 5)
    x, v, pbest, nbest = (rng.normal(size=shape) for _ in range(4))
    draws = rng.random((2, *shape))
    phi1, phi2 = 1.5 * draws[0], 0.6 * draws[1]
    fast = pso_move(x, v, pbest, nbest, 0.7, 1.5, 0.6, draws)
    ref = pso_step_reference(x, v, pbest, nbest, 0.7, phi1, phi2)
    for a, b in zip(fast, ref):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)


def test_ask_draws_phi_from_the_stated_ranges(rng):
    """Replay ask()'s draws by hand: phi1 ~ U(0, c1) then phi2 ~ U(0, c2)."""
    opt = PSO(n_particles=6, w=0.5, c1=1.2, c2=0.9)
    state = opt.init(4, rng)
    x0, _ = opt.ask(state, rng)
    state = opt.tell(state, x0, sphere_fitness(x0))
    seed_state = np.random.default_rng(7)
    moved, new_state = opt.ask(state, seed_state)
    replay = np.random.default_rng(7)
    phi1 = replay.uniform(0, 1.2, (6, 4))
    phi2 = replay.uniform(0, 0.9, (6, 4))
    nbest = np.broadcast_to(state.best_position, (6, 4))  # the best so far
    v, x = pso_step_reference(
        state.position, state.velocity, state.pbest, nbest, 0.5, phi1, phi2
    )
    np.testing.assert_allclose(moved, x, atol=1e-15)
    np.testing.assert_allclose(new_state.velocity, v, atol=1e-15)


def test_ring_best_matches_loop_reference(rng):
    pbest = rng.normal(size=(10, 3))
    fitness = rng.integers(0, 4, size=10).astype(float)  # many ties
    for radius in (1, 2, 4):
        np.testing.assert_array_equal(
            ring_best(pbest, fitness, radius),
            ring_best_reference(pbest, fitness, radius),
        )


def test_global_attractor_is_the_best_so_far_and_a_tie_keeps_the_incumbent(rng):
    """PySwarms' rule: the attractor is the reported best so far, not a recomputed
    lowest-index personal best."""
    opt = PSO(n_particles=4, w=0.0, c1=0.0, c2=1.0)
    state = opt.init(2, rng)
    first = state.position
    state = opt.tell(state, first, np.array([0.0, 3.0, 1.0, 2.0]))
    incumbent = first[1].copy()
    moved, state = opt.ask(state, rng)
    # Particle 0 ties the incumbent's 3.0 and has the lower index: the best stays put.
    state = opt.tell(state, moved, np.array([3.0, 0.0, 0.0, 0.0]))
    np.testing.assert_array_equal(state.best_position, incumbent)
    draws = np.random.default_rng(5)
    moved, _ = opt.ask(state, draws)
    phi2 = np.random.default_rng(5).random((2, 4, 2))[1]
    np.testing.assert_allclose(
        moved, state.position + phi2 * (incumbent - state.position)
    )


def test_initial_swarm_follows_spec_ranges(rng):
    state = PSO(n_particles=500, init_position=1.0, init_velocity=0.1).init(7, rng)
    assert np.all(np.abs(state.position) <= 1.0) and np.abs(state.position).max() > 0.9
    assert np.all(np.abs(state.velocity) <= 0.1) and np.abs(state.velocity).max() > 0.09


@pytest.mark.parametrize("name", OPTIMIZERS)
def test_best_so_far_never_worsens_and_budget_is_exact(name, rng):
    opt = OPTIMIZERS[name]()
    state = opt.init(5, rng)
    previous, evaluations = -np.inf, 0
    for _ in range(15):
        candidates, state = opt.ask(state, rng)
        assert candidates.shape == (8, 5)
        fitness = sphere_fitness(candidates)
        evaluations += len(fitness)
        state = opt.tell(state, candidates, fitness)
        assert state.best_fitness >= previous
        assert state.best_fitness == pytest.approx(
            sphere_fitness(state.best_position[None])[0]
        )
        previous = state.best_fitness
    assert evaluations == 8 * 15 and state.iteration == 15


@pytest.mark.parametrize("name", ["pso", "pso_ring", "pso_clamped"])
def test_personal_best_never_worsens(name, rng):
    opt = OPTIMIZERS[name]()
    state = opt.init(3, rng)
    last = state.pbest_fitness.copy()
    for _ in range(10):
        candidates, state = opt.ask(state, rng)
        state = opt.tell(state, candidates, sphere_fitness(candidates))
        assert np.all(state.pbest_fitness >= last)
        np.testing.assert_allclose(state.pbest_fitness, sphere_fitness(state.pbest))
        last = state.pbest_fitness.copy()


@pytest.mark.parametrize("name", OPTIMIZERS)
def test_ask_and_tell_return_new_state_without_mutating(name, rng):
    opt = OPTIMIZERS[name]()
    state = opt.init(4, rng)
    candidates, state = opt.ask(state, rng)
    state = opt.tell(state, candidates, sphere_fitness(candidates))
    snapshot = {k: np.copy(v) for k, v in vars(state).items()}
    candidates, new_state = opt.ask(state, rng)
    opt.tell(new_state, candidates, sphere_fitness(candidates))
    for key, value in snapshot.items():
        np.testing.assert_array_equal(getattr(state, key), value)


def test_same_seed_same_trajectory():
    def run(seed):
        rng = np.random.default_rng(seed)
        opt = OPTIMIZERS["pso"]()
        state = opt.init(4, rng)
        for _ in range(5):
            c, state = opt.ask(state, rng)
            state = opt.tell(state, c, sphere_fitness(c))
        return state.position
    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_pso_converges_on_a_sphere(rng):
    opt = PSO(n_particles=20, w=0.7, c1=1.5, c2=1.5)
    state = opt.init(3, rng)
    for _ in range(100):
        c, state = opt.ask(state, rng)
        state = opt.tell(state, c, sphere_fitness(c))
    assert state.best_fitness > -1e-6


def test_velocity_clamp_and_position_bound_hold(rng):
    opt = PSO(
        n_particles=8, w=0.9, c1=2.0, c2=2.0, velocity_clamp=0.05, position_bound=1.2
    )
    state = opt.init(3, rng)
    for _ in range(10):
        c, state = opt.ask(state, rng)
        assert np.all(np.abs(c) <= 1.2)
        state = opt.tell(state, c, sphere_fitness(c) * 100)
        assert np.all(np.abs(state.velocity) <= 0.05 + 1e-15)


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"n_particles": 0}, "n_particles"),
        ({"w": -0.1}, "w"),
        ({"c1": float("nan")}, "c1"),
        ({"topology": "star"}, "topology"),
        ({"velocity_clamp": 0.0}, "velocity_clamp"),
    ],
)
def test_invalid_hyperparameters_name_the_field(kwargs, key):
    with pytest.raises(ValueError, match=key):
        PSO(**{"n_particles": 4, **kwargs})


def test_random_search_draws_from_pso_initial_distribution(rng):
    opt = RandomSearch(n_particles=1000, init_position=1.0)
    candidates, _ = opt.ask(opt.init(6, rng), rng)
    assert np.all(np.abs(candidates) <= 1.0)
    assert abs(candidates.mean()) < 0.02 and abs(candidates.var() - 1 / 3) < 0.02


def test_fused_kernel_equals_the_loop_reference_bit_for_bit(rng):
    shape = (13, 7)
    x, v, pbest = (rng.normal(size=shape) for _ in range(3))
    nbest = np.broadcast_to(rng.normal(size=7), shape)  # gbest, as ask() passes it
    draws = rng.random((2, *shape))
    fused = pso_move(x, v, pbest, nbest, 0.7, 1.5, 0.6, draws)
    loops = pso_step_reference(x, v, pbest, nbest, 0.7, 1.5 * draws[0], 0.6 * draws[1])
    for a, b in zip(fused, loops):
        np.testing.assert_array_equal(a, b)

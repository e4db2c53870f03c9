"""Property tests (hypothesis): finite poses for any input, round trips, integrator bounds."""

import math

from closed_form import constant_twist_pose
from hypothesis import given, settings, strategies as st
from mobile_robot_kinematics.core.integrators import METHODS, step_function
from mobile_robot_kinematics.core.kinematics import body_to_world, world_to_body
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
import numpy as np


ANY_FLOAT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0, 0.0]))
BOUNDED = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


@given(psi=st.floats(allow_nan=False, allow_infinity=False),
       zeta=st.tuples(BOUNDED, BOUNDED, BOUNDED))
def test_forward_inverse_round_trip_for_any_finite_psi(psi, zeta):
    """J^-1(psi) J(psi) zeta == zeta for every finite heading, to rounding."""
    back = world_to_body(psi, body_to_world(psi, zeta))
    np.testing.assert_allclose(back, zeta, rtol=1e-12, atol=1e-9)


@given(method=st.sampled_from(METHODS),
       eta=st.tuples(BOUNDED, BOUNDED, BOUNDED), zeta=st.tuples(BOUNDED, BOUNDED, BOUNDED),
       dt=st.floats(min_value=0.0, max_value=10.0))
def test_steps_of_finite_input_are_finite(method, eta, zeta, dt):
    """Every integrator maps finite pose and twist to a finite pose; psi moves by r dt."""
    out = step_function(method)(eta, zeta, dt)
    assert all(math.isfinite(c) for c in out)
    assert out[2] == eta[2] + dt * zeta[2]


@settings(max_examples=150, deadline=None)
@given(method=st.sampled_from(METHODS),
       u=st.floats(-2, 2), v=st.floats(-2, 2), r=st.floats(-2, 2),
       psi0=st.floats(-math.pi, math.pi), dt=st.floats(1e-3, 0.1))
def test_integrators_within_their_order_bound(method, u, v, r, psi0, dt):
    """Against the closed form over 1 s: Euler O(dt), RK4 O(dt^4), exact to rounding."""
    n = int(round(1.0 / dt))
    step = step_function(method)
    eta = (0.0, 0.0, psi0)
    for _ in range(n):
        eta = step(eta, (u, v, r), dt)
    exact = constant_twist_pose((0.0, 0.0, psi0), (u, v, r), [n * dt])[0]
    error = math.hypot(eta[0] - exact[0], eta[1] - exact[1])
    speed, t = math.hypot(u, v), n * dt
    bound = {'euler': 0.6 * speed * t * abs(r) * dt,
             'rk4': speed * t * r ** 4 * dt ** 4 / 1000.0,
             'exact': 0.0}[method] + 1e-12 * (1 + speed)
    assert error <= bound


@settings(max_examples=200, deadline=None)
@given(commands=st.lists(st.tuples(ANY_FLOAT, ANY_FLOAT, ANY_FLOAT,
                                   st.integers(min_value=-10 ** 9, max_value=3 * 10 ** 9)),
                         min_size=1, max_size=20),
       method=st.sampled_from(METHODS), robots=st.sampled_from([1, 3, 20]))
def test_plant_keeps_every_pose_finite_and_wrapped(commands, method, robots):
    """
    Any command floats, any clock steps: every pose stays finite and wrapped.

    NaN, inf, 1e308, subnormals, -0.0; clock steps backwards and leaps; one or three robots
    (plain math per robot) or twenty (one numpy update per step).
    """
    plant = Plant(PlantConfig(integration_method=method, max_catchup=2.0),
                  np.zeros((robots, 3)))
    t = 10 ** 9
    for k, (u, v, r, step) in enumerate(commands):
        plant.command(k % robots, (u, v, r), t)
        t += step
        plant.advance(t)
        assert np.all(np.isfinite(plant.eta)) and np.all(np.isfinite(plant.zeta))
        assert np.all(-math.pi < plant.eta[:, 2]) and np.all(plant.eta[:, 2] <= math.pi)

"""Property tests (hypothesis): finite poses for any input, round trips, integrator bounds."""

import math

from closed_form import constant_twist_pose
from geometry_msgs.msg import Twist, Vector3
from hypothesis import given, HealthCheck, settings, strategies as st
from mobile_robot_kinematics.integrators import METHODS, step_function
from mobile_robot_kinematics.kinematics import body_to_world, world_to_body
from mobile_robot_kinematics.simulator_node import SimulatorNode
import numpy as np
import pytest
from rclpy.parameter import Parameter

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


@pytest.fixture(scope='module')
def simulator():
    """One simulator on sim time (no clock: only step() moves it), shared by the examples."""
    import rclpy
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = SimulatorNode(context=context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('integration_method', value='exact')])
    yield node
    node.destroy_node()
    context.try_shutdown()


@settings(max_examples=200, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(commands=st.lists(st.tuples(ANY_FLOAT, ANY_FLOAT, ANY_FLOAT,
                                   st.floats(min_value=0.0, max_value=2.0)),
                         min_size=1, max_size=20),
       method=st.sampled_from(METHODS))
def test_simulator_step_keeps_pose_finite_and_wrapped(simulator, commands, method):
    """Any command floats (NaN, inf, 1e308, subnormals, -0.0), any dt: the pose stays sane."""
    simulator.set_parameters([Parameter('integration_method', value=method)])
    for u, v, r, dt in commands:
        # The node's own callback, given a real message (what the subscription would call).
        simulator._on_cmd_vel(Twist(linear=Vector3(x=u, y=v), angular=Vector3(z=r)))
        simulator.step(dt)
        x, y, psi = simulator.eta
        assert math.isfinite(x) and math.isfinite(y)
        assert -math.pi < psi <= math.pi
        assert all(math.isfinite(c) for c in simulator.zeta)


def test_step_refuses_a_bad_dt(simulator):
    """step() names a NaN or negative dt instead of corrupting the pose."""
    for dt in (math.nan, -0.1, math.inf):
        with pytest.raises(ValueError, match='dt must be a finite number >= 0'):
            simulator.step(dt)

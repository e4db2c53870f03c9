"""
Benchmarks 1 and 2: the offline simulation against the lecture's per-step loop, and one step.

Run on its own: ``python bench/bench_core.py`` (after ``source install/setup.bash``).
"""

import math
import sys
import timeit
import tracemalloc

from common import alternate, table
from mobile_robot_kinematics.core.integrators import METHODS, step_function
from mobile_robot_kinematics.core.kinematics import wrap_angle_scalar
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.simulation import simulate, time_grid
import numpy as np

ETA0 = (0.0, 0.0, math.pi / 4)
DT = 0.01


def lecture_loop(zeta, n):
    """Return the lecture's algorithm literally: eta(:, i+1) = eta(:, i) + dt * J(psi) * zeta."""
    eta = np.zeros((3, n))
    eta[:, 0] = ETA0
    for i in range(n - 1):
        psi = eta[2, i]
        jac = np.array([[math.cos(psi), -math.sin(psi), 0.0],
                        [math.sin(psi), math.cos(psi), 0.0], [0.0, 0.0, 1.0]])
        eta[:, i + 1] = eta[:, i] + DT * (jac @ zeta[i])
    return eta.T


def simulation_rows(sizes=(1000, 200000, 1000000)):
    """
    Time simulate() (constant and array zeta) against the literal loop at each N.

    After a warm-up of both, the two alternate; each simulate() figure is the mean of a batch
    of calls lasting about as long as one loop, each loop figure one run; medians are kept.
    """
    rows = []
    for n in sizes:
        t_final = DT * (n - 1)
        t = time_grid(DT, t_final)
        array = np.column_stack([0.1 + 0.05 * np.sin(t), 0.05 * np.cos(t), 0.2 * np.sin(0.3 * t)])
        constant = (0.1, 0.05, 0.2)
        repeats = 7 if n <= 200000 else 3
        batch = 20 if n <= 200000 else 5
        results = {}
        for label, zeta, rows_zeta in (('constant', constant, np.broadcast_to(constant, (n, 3))),
                                       ('array', array, array)):
            def vectorized(zeta=zeta):
                for _ in range(batch):
                    results['fast'] = simulate(zeta, ETA0, DT, t_final).eta

            def looped(rows_zeta=rows_zeta):
                results['slow'] = lecture_loop(rows_zeta, n)
            vectorized()
            looped()
            fast, slow = alternate(vectorized, looped, repeats)
            fast /= batch
            diff = float(np.abs(results['fast'] - results['slow']).max())
            tracemalloc.start()
            simulate(zeta, ETA0, DT, t_final)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            rows.append([f'{n:.0e}', label, f'{fast * 1e3:.2f}', f'{slow * 1e3:.0f}',
                         f'**{slow / fast:.0f}x**', f'{n / fast:.2e}', f'{peak / n:.0f}',
                         f'{diff:.1e}'])
            print(f'  simulate N={n:.0e} {label}: {fast * 1e3:.2f} ms vs loop '
                  f'{slow * 1e3:.0f} ms ({slow / fast:.0f}x), max diff {diff:.1e}',
                  file=sys.stderr)
    return table(['N', 'zeta', 'simulate [ms]', 'lecture loop [ms]', 'speed-up', 'steps/s',
                  'peak bytes/step', 'max abs diff [m]'], rows)


def step_rows(number=200000):
    """Microseconds per scalar step for each method, beside the lecture's numpy step."""
    zeta = (0.3, 0.1, 0.5)
    jz = np.array(zeta)

    def numpy_step(eta=np.array(ETA0)):
        psi = eta[2]
        jac = np.array([[math.cos(psi), -math.sin(psi), 0.0],
                        [math.sin(psi), math.cos(psi), 0.0], [0.0, 0.0, 1.0]])
        return eta + DT * (jac @ jz)
    rows = []
    for method in METHODS:
        step = step_function(method)
        times, base = [], []
        for _ in range(5):
            times.append(timeit.timeit(lambda: step(ETA0, zeta, DT), number=number) / number)
            base.append(timeit.timeit(numpy_step, number=number // 10) / (number // 10))
        fast, slow = sorted(times)[2], sorted(base)[2]
        rows.append([method, f'**{fast * 1e6:.2f}**', f'{slow * 1e6:.2f}', f'{slow / fast:.1f}x'])
        print(f'  step {method}: {fast * 1e6:.2f} us (numpy J step {slow * 1e6:.2f} us)',
              file=sys.stderr)
    return table(['method', 'us / step (scalar path)', 'lecture numpy step [us]', 'ratio'],
                 rows)


class TodaysTick:
    """
    The simulator node's per-tick integration before the plant (commit b118c49), ROS-free.

    Kept here as the baseline of the plant's per-tick cost: the same checks and steps.
    """

    def __init__(self, zeta, dt):
        self.eta, self.zeta, self.dt = (0.0, 0.0, 0.0), zeta, dt
        self.t_state, self.cmd_time, self.timed_out = 0, 0, False
        self.timeout_ns, self.max_gap = 3600 * 10 ** 9, 1.0

    @staticmethod
    def step(eta, zeta, dt):
        x, y, psi = eta
        u, v, r = zeta
        c, s = math.cos(psi), math.sin(psi)
        return (x + dt * (c * u - s * v), y + dt * (s * u + c * v), psi + dt * r)

    def advance_to(self, t_ns):
        gap = (t_ns - self.t_state) * 1e-9
        if gap < 0.0 or gap > self.max_gap:
            self.t_state = t_ns
            return
        if self.cmd_time is not None and not self.timed_out:
            if self.cmd_time + self.timeout_ns <= t_ns:
                self.timed_out = True
        self.integrate((t_ns - self.t_state) * 1e-9)
        self.t_state = t_ns

    def integrate(self, duration):
        if duration <= 0.0 or self.zeta == (0.0, 0.0, 0.0):
            return
        n = max(1, math.ceil(duration / self.dt - 1e-9))
        h = duration / n
        eta = self.eta
        for _ in range(n):
            eta = self.step(eta, self.zeta, h)
            eta = (eta[0], eta[1], wrap_angle_scalar(eta[2]))
        if all(math.isfinite(c) for c in eta):
            self.eta = eta


def tick_rows(ticks=100000):
    """Microseconds per tick of the time rules: the plant (1 and N robots) beside today's path."""
    dt_ns = 10_000_000
    zeta = (0.3, 0.1, 0.5)
    rows = []
    for count in (1, 10, 100, 1000):
        n = ticks if count == 1 else max(200, ticks // count)
        plant = Plant(PlantConfig(dt=0.01, cmd_timeout=3600.0), np.zeros((count, 3)))
        for i in range(count):
            plant.command(i, zeta, 0)
        today = TodaysTick(zeta, 0.01)

        def run_plant(state={'t': 0}):
            t = state['t']
            for k in range(1, n + 1):
                plant.advance(t + k * dt_ns)
            state['t'] = t + n * dt_ns

        def run_today(state={'t': 0}):
            t = state['t']
            for k in range(1, n + 1):
                today.advance_to(t + k * dt_ns)
            state['t'] = t + n * dt_ns
        fast, slow = alternate(run_plant, run_today, 5)
        per_tick, per_today = fast / n, slow / n
        rows.append([str(count), f'**{per_tick * 1e6:.2f}**', f'{per_tick / count * 1e6:.3f}',
                     f'{per_today * 1e6:.2f}' if count == 1 else f'{per_today * 1e6 * count:.0f}'
                     ' (N separate)', f'{per_today * count / per_tick:.2f}'])
        print(f'  plant tick N={count}: {per_tick * 1e6:.2f} us ({per_tick / count * 1e6:.3f} us '
              f'per robot); today {per_today * 1e6:.2f} us per robot', file=sys.stderr)
    return table(['robots', 'plant.advance [us / tick]', 'per robot [us]',
                  "today's per-tick path [us / tick]", 'speed ratio'], rows)


if __name__ == '__main__':
    print(simulation_rows())
    print()
    print(step_rows())
    print()
    print(tick_rows())

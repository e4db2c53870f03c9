"""The ``simulate`` tool: defaults are the lecture's run; outputs; one-line errors, exit 2."""

import csv
import math
import os
import subprocess

from helpers import installed, REPO, run_main
from mobile_robot_kinematics.tools.simulate_cli import main
import numpy as np
from PIL import Image
import pytest


def read_csv(path):
    """Return the header and the rows of a CSV as floats."""
    with open(path) as stream:
        rows = list(csv.reader(stream))
    return rows[0], np.array(rows[1:], dtype=float)


def test_installed_tool_writes_the_lectures_csv(tmp_path):
    """As `ros2 run mobile_robot_kinematics simulate` would: source the workspace, run, read."""
    out = tmp_path / 'lecture.csv'
    command = f'source install/setup.bash && {installed("simulate")} --csv {out}'
    done = subprocess.run(['bash', '-c', command], cwd=REPO, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert 'x = 0.353553 m, y = 1.060660 m' in done.stdout
    header, data = read_csv(out)
    assert header == ['t', 'x', 'y', 'psi', 'u', 'v', 'r']
    assert data.shape == (101, 7)
    np.testing.assert_allclose(data[-1, :4], (10.0, 0.35355339, 1.06066017, math.pi / 4),
                               atol=1e-8)
    np.testing.assert_allclose(data[:, 4:], np.broadcast_to((0.1, 0.05, 0.0), (101, 3)))


def test_plot_and_animation(tmp_path, capsys):
    """--plot writes a PNG and --animate a GIF with one frame per sample (up to the cap)."""
    png, gif = tmp_path / 'out' / 'run.png', tmp_path / 'out' / 'run.gif'
    code = run_main(main, '--zeta', '0.2', '0', '0.5', '--t-final', '4', '--method', 'exact',
                    '--plot', str(png), '--animate', str(gif))
    assert code == 0
    with Image.open(png) as image:
        assert image.format == 'PNG' and image.size[0] >= 800
    with Image.open(gif) as image:
        assert image.format == 'GIF' and image.n_frames == 41
    assert f'wrote animation: {gif}' in capsys.readouterr().out


def test_zeta_csv_zero_order_hold(tmp_path):
    """A t,u,v,r file: each row holds from its t; here a turn in place, then a straight."""
    source = tmp_path / 'zeta.csv'
    source.write_text(f't,u,v,r\n0,0,0,{math.pi / 2}\n1,1,0,0\n')
    out = tmp_path / 'run.csv'
    assert run_main(main, '--zeta-csv', str(source), '--eta0', '0', '0', '0', '--t-final', '2',
                    '--method', 'exact', '--csv', str(out), '--quiet') == 0
    _, data = read_csv(out)
    np.testing.assert_allclose(data[-1, 1:4], (0.0, 1.0, math.pi / 2), atol=1e-12)


@pytest.mark.parametrize('args, message', [
    (['--dt', '0'], 'argument --dt: must be > 0'),
    (['--dt', '-0.1'], 'argument --dt: must be > 0'),
    (['--dt', 'nan'], "argument --dt: must be finite (got 'nan')"),
    (['--t-final', '0.01'], 'argument --t-final: must be >= dt'),
    (['--zeta', '1', 'x', '0'], "argument --zeta: not a number: 'x'"),
    (['--eta0', '0', 'inf', '0'], "argument --eta0: must be finite (got 'inf')"),
    (['--method', 'heun'], "argument --method: invalid choice: 'heun'"),
    (['--zeta-csv', '/nonexistent/zeta.csv'], '/nonexistent/zeta.csv: cannot read'),
    (['--bogus'], 'unrecognized arguments: --bogus'),
])
def test_bad_input_one_line_exit_2(args, message, capsys):
    """Each bad flag gets exit code 2 and one line on stderr naming it; no traceback."""
    assert run_main(main, *args) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and message in err, err
    assert 'Traceback' not in err


@pytest.mark.parametrize('text, message', [
    ('t,u,v\n0,1,0\n', ':1: missing column r'),
    ('t,u,v,r\n0,1,0,0\n1,1,zero,0\n', ':3: v is not a number'),
    ('t,u,v,r\n0,1,0,0\n0,1,0,0\n', ':3: t is not strictly increasing'),
])
def test_malformed_zeta_csv(tmp_path, text, message, capsys):
    """A malformed zeta file is named with its line; exit code 2."""
    source = tmp_path / 'zeta.csv'
    source.write_text(text)
    assert run_main(main, '--zeta-csv', str(source)) == 2
    err = capsys.readouterr().err
    assert f'{source}{message}' in err and err.count('\n') == 1


def test_installed_tool_bad_input_has_no_traceback(tmp_path):
    """The installed script exits 2 with one line for a bad flag."""
    done = subprocess.run([installed('simulate'), '--dt', 'abc'], capture_output=True,
                          text=True, timeout=60, env=os.environ.copy())
    assert done.returncode == 2
    assert done.stderr.strip() == "simulate: error: argument --dt: not a number: 'abc'"


def test_mecanum_wheel_speeds(tmp_path, capsys):
    """--drive mecanum --omega: sideways wheel pattern moves the robot left; w columns in CSV."""
    out, png, gif = tmp_path / 'w.csv', tmp_path / 'w.png', tmp_path / 'w.gif'
    assert run_main(main, '--drive', 'mecanum', '--omega', '-6', '6', '6', '-6', '--eta0', '0',
                    '0',
                    '0', '--t-final', '2', '--csv', str(out), '--plot', str(png),
                    '--animate', str(gif), '--quiet') == 0
    header, data = read_csv(out)
    assert header[-4:] == ['w1', 'w2', 'w3', 'w4']
    np.testing.assert_allclose(data[-1, 1:4], (0.0, 0.6, 0.0), atol=1e-12)
    np.testing.assert_allclose(data[:, 4:7], np.broadcast_to((0.0, 0.3, 0.0), (21, 3)),
                               atol=1e-12)
    with Image.open(png) as image:
        assert image.size[1] > 900  # the extra row of wheel speeds


def test_differential_projects_a_sideways_zeta(tmp_path):
    """--drive differential with --zeta: v is projected away; the wheel speeds are written."""
    out = tmp_path / 'd.csv'
    assert run_main(main, '--drive', 'differential', '--zeta', '0.5', '0.3', '0', '--eta0',
                    '0', '0',
                    '0', '--t-final', '1', '--csv', str(out), '--quiet') == 0
    _, data = read_csv(out)
    np.testing.assert_allclose(data[-1, 1:4], (0.5, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(data[0, 7:], (10.0, 10.0), atol=1e-12)


@pytest.mark.parametrize('args, message', [
    (['--drive', 'mecanum', '--omega', '1', '2'], 'a mecanum drive has 4 wheels'),
    (['--omega', '1', '2'], '--omega/--omega-csv: needs --drive'),
    (['--drive', 'omni', '--wheel-radius', '0', '--omega', '1', '1', '1'],
     'argument --wheel-radius: must be > 0'),
])
def test_bad_wheel_input(args, message, capsys):
    """Wheel flags are checked: one line, exit 2."""
    assert run_main(main, *args) == 2
    err = capsys.readouterr().err
    assert message in err and err.count('\n') == 1, err

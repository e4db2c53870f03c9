"""The URDF: a well-formed tree whose wheels sit and roll where W says they do."""

from xml.etree import ElementTree

from helpers import run_installed
from mobile_robot_kinematics.core.parameters import SIMULATOR_SPECS
from mobile_robot_kinematics.core.robot_description import urdf
from mobile_robot_kinematics.core.wheels import DRIVES, make_drive
import numpy as np
import pytest


GEOMETRY = {'wheel_radius': 0.07, 'track_width': 0.42, 'half_length': 0.21,
            'half_width': 0.17, 'base_radius': 0.2, 'omni_angles': [30.0, 150.0, 270.0]}
# The roller direction of each mecanum wheel (X arrangement): not in a URDF, a property of
# the wheels; omega R = (v_wheel . d) + ROLLERS[i] (v_wheel . n), n the left normal of d.
ROLLERS = (-1.0, 1.0, 1.0, -1.0)


def parse(text):
    """Return (root, {link name}, {joint name: element}) of a URDF string."""
    root = ElementTree.fromstring(text)
    links = {link.get('name') for link in root.iter('link')}
    joints = {joint.get('name'): joint for joint in root.iter('joint')}
    return root, links, joints


def numbers(element, attribute):
    """Return the floats of an xyz / rpy attribute."""
    return [float(v) for v in element.get(attribute).split()]


@pytest.mark.parametrize('drive', ('body',) + DRIVES)
def test_links_form_one_tree_rooted_at_the_base(drive):
    """Every joint's parent and child exist; each link but the base has one parent."""
    root, links, joints = parse(urdf(drive, base_frame_id='chassis', **GEOMETRY))
    assert root.tag == 'robot'
    children = [joint.find('child').get('link') for joint in joints.values()]
    for joint in joints.values():
        assert joint.find('parent').get('link') in links
        assert joint.find('child').get('link') in links
    assert sorted(children) == sorted(links - {'chassis'})  # one parent each, root = base
    assert len(set(children)) == len(children)
    for link in root.iter('link'):
        assert link.find('visual/geometry') is not None


@pytest.mark.parametrize('drive', DRIVES)
def test_wheel_joints_are_the_joint_states_names_at_the_wheel_positions(drive):
    """Joint names and order as in joint_states; origins at W's wheel positions."""
    wheels = make_drive(drive, **GEOMETRY)
    _, _, joints = parse(urdf(drive, wheel_joint_prefix='r1_', **GEOMETRY))
    assert list(joints) == ['r1_' + name for name in wheels.wheel_names] + ['base_scan_joint']
    del joints['base_scan_joint']
    for joint, position in zip(joints.values(), wheels.positions):
        assert joint.get('type') == 'continuous'
        np.testing.assert_allclose(numbers(joint.find('origin'), 'xyz'), [*position, 0.0],
                                   atol=1e-9)
    cylinders = [link.find('visual/geometry/cylinder') for link in
                 ElementTree.fromstring(urdf(drive, scan_frame_id='', **GEOMETRY))
                 .iter('link')][1:]
    assert all(float(c.get('radius')) == GEOMETRY['wheel_radius'] for c in cylinders)


def body_twist_from_urdf(text, omega, radius, drive):
    """Solve the rolling constraints of the URDF's wheels (origins, axes) for zeta."""
    _, _, joints = parse(text)
    rows, speeds = [], []
    wheels = [joint for joint in joints.values() if joint.get('type') == 'continuous']
    for i, joint in enumerate(wheels):
        px, py, _ = numbers(joint.find('origin'), 'xyz')
        ax, ay, _ = numbers(joint.find('axis'), 'xyz')
        d = np.array([ay, -ax])           # rolling direction: axis x z
        n = np.array([-d[1], d[0]])
        # Velocity of the wheel centre: (u - r py, v + r px).
        if drive == 'mecanum':
            direction = d + ROLLERS[i] * n
        else:
            direction = d
        rows.append([direction[0], direction[1], -direction[0] * py + direction[1] * px])
        speeds.append(omega[i] * radius)
    zeta, *_ = np.linalg.lstsq(np.array(rows), np.array(speeds), rcond=None)
    return zeta


@pytest.mark.parametrize('drive', DRIVES)
def test_rolling_the_wheels_by_w_plus_moves_the_robot_as_w_says(drive):
    """Wheel speeds W^+ zeta on the URDF's wheels (from its own origins and axes) gives W omega."""
    wheels = make_drive(drive, **GEOMETRY)
    text = urdf(drive, **GEOMETRY)
    for zeta in ((0.4, 0.0, 0.0), (0.0, 0.0, 1.0), (0.3, 0.2, -0.5), (-0.1, 0.3, 0.2)):
        omega = wheels.to_wheels(zeta)
        expected = wheels.to_body(omega)  # the nearest feasible twist for a non-holonomic drive
        got = body_twist_from_urdf(text, omega, GEOMETRY['wheel_radius'], drive)
        np.testing.assert_allclose(got, expected, atol=1e-9)
        if drive in ('mecanum', 'omni'):
            np.testing.assert_allclose(got, zeta, atol=1e-9)


def test_forward_rolling_axis_is_plus_y_for_standard_wheels():
    """A positive wheel speed rolls the robot forward: axis +y (REP 103)."""
    _, _, joints = parse(urdf('differential', scan_frame_id='', **GEOMETRY))
    for joint in joints.values():
        assert numbers(joint.find('axis'), 'xyz') == pytest.approx([0.0, 1.0, 0.0])


def test_defaults_are_the_simulator_parameters():
    """urdf()'s geometry defaults are the declared simulator defaults (one declaration)."""
    import inspect
    declared = {spec.name: spec.default for spec in SIMULATOR_SPECS}
    checked = 0
    for name, parameter in inspect.signature(urdf).parameters.items():
        if name in declared:
            default = parameter.default
            assert (list(default) if isinstance(default, tuple) else default) == declared[name]
            checked += 1
    assert checked == 10  # drive, the six geometry values, the joint prefix, two frames


def test_installed_tool_prints_the_urdf(tmp_path):
    """robot_description --drive mecanum > robot.urdf; a --params-file gives the geometry."""
    code, out, err = run_installed('robot_description', '--drive', 'mecanum')
    assert code == 0, err
    assert out == urdf('mecanum')
    params = tmp_path / 'p.yaml'
    params.write_text('/**:\n  ros__parameters:\n    drive: omni\n    wheel_radius: 0.09\n')
    code, out, err = run_installed('robot_description', '--params-file', str(params),
                                   '--base-radius', '0.3')
    assert code == 0, err
    assert out == urdf('omni', wheel_radius=0.09, base_radius=0.3)


@pytest.mark.parametrize('args, message', [
    (('--drive', 'tank'), "argument --drive: invalid choice: 'tank'"),
    (('--drive', 'mecanum', '--wheel-radius', '-1'), 'wheel_radius must be a finite number > 0'),
    (('--wheel-radius', 'nan'), "argument --wheel-radius: must be finite (got 'nan')"),
    (('--params-file', '/nonexistent.yaml'), '/nonexistent.yaml'),
])
def test_installed_tool_bad_input_exits_2_with_one_line(args, message):
    """Bad input: one line naming it, exit code 2, no traceback."""
    code, out, err = run_installed('robot_description', *args)
    assert code == 2 and out == ''
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], err


@pytest.mark.parametrize('drive', ('body',) + tuple(DRIVES))
def test_geometry_read_back(drive):
    """read_geometry gives back the drive and the geometry a URDF was made with."""
    from mobile_robot_kinematics.core.robot_description import read_geometry
    name, values = read_geometry(urdf(drive, name='r2', **GEOMETRY))
    assert name == 'r2' and values == {'drive': drive, **GEOMETRY}
    with pytest.raises(ValueError, match='none'):
        read_geometry('<robot name="other"><link name="base_link"/></robot>')


@pytest.mark.parametrize('drive', ['body', 'differential', 'omni'])
def test_the_laser_is_mounted_at_the_base_origin_by_a_fixed_joint(drive):
    """scan_frame_id: a link of that name, fixed to the base at its origin (the scans' origin)."""
    root, links, joints = parse(urdf(drive, **GEOMETRY))  # mounted by default
    assert 'base_scan' in links
    joint = joints['base_scan_joint']
    assert joint.get('type') == 'fixed' and joint.find('parent').get('link') == 'base_link'
    assert numbers(joint.find('origin'), 'xyz') == [0.0, 0.0, 0.0]
    assert 'base_scan' not in parse(urdf(drive, scan_frame_id='', **GEOMETRY))[1]

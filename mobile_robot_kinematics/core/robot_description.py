"""
The robot's URDF, built from the same geometry as W, so RViz shows the wheels where W has them.

A base link (``base_frame_id``, at wheel-axle height) and, for a wheeled drive, one continuous
joint per wheel named exactly as in joint_states (``wheel_joint_prefix`` + the drive's wheel
name), at the wheel's position (x, y) in the base frame. A wheel rolling the robot forward in
the direction d for a positive speed spins about the axis z x d, so that d = axis x z: +y for
the differential, skid-steer and mecanum wheels, pointing to the centre for omni wheels.
"""

import math
from xml.etree import ElementTree

from mobile_robot_kinematics.core.wheels import make_drive

WHEEL_WIDTH = 0.5   # of the wheel radius
BODY_SIZE = (0.3, 0.2, 0.1)  # a box for drive 'body' (m)
GEOMETRY_TAG = 'mobile_robot_kinematics'
GEOMETRY = ('wheel_radius', 'track_width', 'half_length', 'half_width', 'base_radius')


def rolling_direction(drive, i):
    """Return the unit (dx, dy) in which a positive speed of wheel i rolls the robot."""
    if drive.name == 'omni':
        x, y = drive.positions[i]
        radius = math.hypot(x, y)
        return (-y / radius, x / radius)  # tangential, counter-clockwise
    return (1.0, 0.0)


def _fmt(*values):
    return ' '.join(f'{value:.9g}' for value in values)


def _link(robot, name, geometry, size, xyz='0 0 0', rpy='0 0 0', colour=(0.6, 0.6, 0.6)):
    link = ElementTree.SubElement(robot, 'link', name=name)
    visual = ElementTree.SubElement(link, 'visual')
    ElementTree.SubElement(visual, 'origin', xyz=xyz, rpy=rpy)
    shape = ElementTree.SubElement(ElementTree.SubElement(visual, 'geometry'), geometry)
    for key, value in size.items():
        shape.set(key, _fmt(value) if isinstance(value, float) else value)
    material = ElementTree.SubElement(visual, 'material', name=f'{name}_colour')
    ElementTree.SubElement(material, 'color', rgba=_fmt(*colour, 1.0))


def body_radius(drive='body', wheel_radius=0.05, track_width=0.3, half_length=0.15,
                half_width=0.15, base_radius=0.15, omni_angles=(0.0, 120.0, 240.0)):
    """Return the radius of the circle around the body ``urdf`` draws (the default footprint)."""
    if drive == 'body':
        return 0.5 * math.hypot(BODY_SIZE[0], BODY_SIZE[1])
    if drive == 'omni':
        return 0.8 * base_radius
    wheels = make_drive(drive, wheel_radius, track_width, half_length, half_width, base_radius,
                        omni_angles)
    xs, ys = wheels.positions[:, 0], wheels.positions[:, 1]
    length = max(2.0 * float(abs(xs).max()) + 2.0 * wheel_radius, 0.8 * track_width)
    width = max(2.0 * float(abs(ys).max()) - WHEEL_WIDTH * wheel_radius, wheel_radius)
    return 0.5 * math.hypot(length, width)


def urdf(drive='body', wheel_radius=0.05, track_width=0.3, half_length=0.15, half_width=0.15,
         base_radius=0.15, omni_angles=(0.0, 120.0, 240.0), wheel_joint_prefix='',
         base_frame_id='base_link', name='mobile_robot', scan_frame_id='base_scan'):
    """
    Return the URDF (an XML string) of a robot with the simulator's geometry parameters.

    A laser link ``scan_frame_id`` ('' = none) is mounted by a fixed joint at the base origin,
    where the simulator casts its scans.
    """
    robot = ElementTree.Element('robot', name=name)
    # The simulator's own parameters, read back when the URDF spawns a robot (URDF parsers
    # ignore elements they do not know).
    ElementTree.SubElement(robot, GEOMETRY_TAG, drive=drive, wheel_radius=_fmt(wheel_radius),
                           track_width=_fmt(track_width), half_length=_fmt(half_length),
                           half_width=_fmt(half_width), base_radius=_fmt(base_radius),
                           omni_angles=_fmt(*omni_angles))
    if drive == 'body':
        _link(robot, base_frame_id, 'box', {'size': _fmt(*BODY_SIZE)})
        _scanner(robot, base_frame_id, scan_frame_id)
        return _text(robot)
    wheels = make_drive(drive, wheel_radius, track_width, half_length, half_width,
                        base_radius, omni_angles)
    xs, ys = wheels.positions[:, 0], wheels.positions[:, 1]
    if drive == 'omni':
        _link(robot, base_frame_id, 'cylinder',
              {'radius': float(0.8 * base_radius), 'length': float(wheel_radius)})
    else:
        length = max(2.0 * float(abs(xs).max()) + 2.0 * wheel_radius, 0.8 * track_width)
        width = max(2.0 * float(abs(ys).max()) - WHEEL_WIDTH * wheel_radius, wheel_radius)
        _link(robot, base_frame_id, 'box', {'size': _fmt(length, width, wheel_radius)})
    for i, wheel in enumerate(wheels.wheel_names):
        joint_name = wheel_joint_prefix + wheel
        link_name = joint_name.removesuffix('_joint') + '_link'
        dx, dy = rolling_direction(wheels, i)
        axis = (-dy, dx)  # z x d
        yaw = math.atan2(axis[1], axis[0])
        _link(robot, link_name, 'cylinder',
              {'radius': float(wheel_radius), 'length': float(WHEEL_WIDTH * wheel_radius)},
              rpy=_fmt(0.0, math.pi / 2, yaw), colour=(0.1, 0.1, 0.1))
        joint = ElementTree.SubElement(robot, 'joint', name=joint_name, type='continuous')
        ElementTree.SubElement(joint, 'parent', link=base_frame_id)
        ElementTree.SubElement(joint, 'child', link=link_name)
        ElementTree.SubElement(joint, 'origin', xyz=_fmt(xs[i], ys[i], 0.0), rpy='0 0 0')
        ElementTree.SubElement(joint, 'axis', xyz=_fmt(axis[0], axis[1], 0.0))
    _scanner(robot, base_frame_id, scan_frame_id)
    return _text(robot)


def _scanner(robot, base_frame_id, scan_frame_id):
    """Mount the laser link (a small cylinder) at the base origin, by a fixed joint."""
    if not scan_frame_id:
        return
    _link(robot, scan_frame_id, 'cylinder', {'radius': 0.03, 'length': 0.04},
          colour=(0.2, 0.2, 0.2))
    joint = ElementTree.SubElement(robot, 'joint', name=f'{scan_frame_id}_joint', type='fixed')
    ElementTree.SubElement(joint, 'parent', link=base_frame_id)
    ElementTree.SubElement(joint, 'child', link=scan_frame_id)
    ElementTree.SubElement(joint, 'origin', xyz='0 0 0', rpy='0 0 0')


def _text(robot):
    ElementTree.indent(robot)
    return '<?xml version="1.0"?>\n' + ElementTree.tostring(robot, encoding='unicode') + '\n'


def read_geometry(text):
    """
    Return (robot name, {drive and geometry parameters}) of a URDF that ``urdf`` made.

    ValueError says why the text is not such a URDF.
    """
    try:
        robot = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        raise ValueError(f'not XML: {error}') from None
    element = robot.find(GEOMETRY_TAG)
    if robot.tag != 'robot' or element is None:
        raise ValueError(f'a URDF made by robot_description has a <{GEOMETRY_TAG}> element '
                         'with the drive and its geometry; this one has none')
    values = {'drive': element.get('drive', '')}
    try:
        for key in GEOMETRY:
            if key in element.attrib:
                values[key] = float(element.get(key))
        if 'omni_angles' in element.attrib:
            values['omni_angles'] = [float(v) for v in element.get('omni_angles').split()]
    except ValueError:
        raise ValueError(f'<{GEOMETRY_TAG} {key}="{element.get(key)}">: not a number') from None
    return robot.get('name', ''), values

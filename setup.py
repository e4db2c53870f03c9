"""Install the mobile_robot_kinematics ament_python package."""

from glob import glob
import os

from setuptools import Extension, find_packages, setup

package_name = 'mobile_robot_kinematics'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'bench']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'config'), glob('config/*.yaml')),
        (os.path.join('share', package_name, 'launch'), glob('launch/*.launch.py')),
        (os.path.join('share', package_name, 'rviz'), glob('rviz/*.rviz')),
        (os.path.join('share', package_name, 'foxglove'), glob('foxglove/*.json')),
        (os.path.join('share', package_name, 'worlds'), glob('worlds/*')),
    ],
    # the scan cast's C kernel, called through ctypes (core/scan.py casts with numpy without
    # it); nothing fused or reordered, so that both give the same ranges bit for bit
    ext_modules=[Extension(package_name + '.core._cast', [package_name + '/core/_cast.c'],
                           extra_compile_args=['-O2', '-ffp-contract=off', '-fno-math-errno'])],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='mobile_robot_kinematics maintainers',
    maintainer_email='mobile-robot-kinematics@example.org',
    description='Kinematic simulation and control of a land-based mobile robot.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'simulate = mobile_robot_kinematics.tools.entry_points:simulate',
            'simulator = mobile_robot_kinematics.tools.entry_points:simulator',
            'controller = mobile_robot_kinematics.tools.entry_points:controller',
            'demo = mobile_robot_kinematics.tools.entry_points:demo',
            'record = mobile_robot_kinematics.tools.entry_points:record',
            'foxglove = mobile_robot_kinematics.tools.entry_points:foxglove',
            'robot_description = mobile_robot_kinematics.tools.entry_points:robot_description',
        ],
    },
)

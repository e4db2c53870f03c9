"""
The package as it was at an earlier commit, to time beside today's: never a copy in the tree.

``extract(folder)`` writes the package of a commit from the repository's own history (``git
archive``) into ``folder``; a benchmark process that puts the folder first on PYTHONPATH runs
that code (the message packages and simulation_interfaces still come from the sourced install,
which both versions share). ``COMMIT``: main before the world became a core object (issue 27);
``TRACKER_COMMIT``: main before the one-tracker rework (the Tracker and the FleetTracker);
``ISSUE_35_COMMIT``: main before the layers of issue 35 (the core returning what happened).
"""

import os
import subprocess

COMMIT = '994aae873ad6f26e4319faf2a9890cc2a26cc44a'  # main before issue 27
TRACKER_COMMIT = '65a59d90b173488d5aa44eca6b3e1b34761e3931'  # before the one-tracker rework
ISSUE_35_COMMIT = '09ca6e9cbb638190a4a25d585b3d1e7fb4d7e654'  # main before issue 35 (layers)
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def extract(folder, name=None, commit=COMMIT):
    """
    Write mobile_robot_kinematics/ of ``commit`` into ``folder``; return the folder.

    With ``name`` the package is renamed (its folder and every import of it), so that it loads
    beside today's in one process: both then run on the same interpreter, heap and CPU.
    """
    archive = subprocess.run(['git', '-C', REPO, 'archive', commit, 'mobile_robot_kinematics'],
                             check=True, capture_output=True).stdout
    subprocess.run(['tar', '-x', '-C', folder], input=archive, check=True)
    if name:
        old = os.path.join(folder, 'mobile_robot_kinematics')
        for root, _, files in os.walk(old):
            for file in files:
                if file.endswith('.py'):
                    path = os.path.join(root, file)
                    with open(path) as stream:
                        text = stream.read()
                    with open(path, 'w') as stream:
                        stream.write(text.replace('mobile_robot_kinematics', name))
        os.rename(old, os.path.join(folder, name))
    _copy_kernel(os.path.join(folder, name or 'mobile_robot_kinematics', 'core'))
    return folder


def _copy_kernel(core):
    """
    Put the built scan kernel (core/_cast.c, unchanged since it came) beside the extracted core.

    git holds its source only; without the built module the code before would cast with numpy.
    """
    import glob
    import shutil
    import mobile_robot_kinematics.core as today
    if os.path.exists(os.path.join(core, '_cast.c')):
        for built in glob.glob(os.path.join(os.path.dirname(today.__file__), '_cast*.so')):
            shutil.copy(built, core)

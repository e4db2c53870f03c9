"""
Point the ROS 2 wheels' CMake exports at this Python, so CMake interface packages build on them.

The wheels were built in a manylinux image: their rosidl_generator_py export files name that
image's /opt/python/<tag> headers and site-packages. Rewrites them to the running interpreter's;
idempotent. Usage: python3 patch_wheel_cmake.py PREFIX (the venv whose share/ holds the wheels).
"""

import os
import re
import sys
import sysconfig


def main(prefix):
    """Rewrite every *.cmake under prefix that names the build image's Python prefix."""
    paths = sysconfig.get_paths()
    version = '%d.%d' % sys.version_info[:2]
    pattern = re.compile(r'/opt/python/cp\d+-cp\d+')
    changed = 0
    for root, _, files in os.walk(os.path.join(prefix, 'share')):
        for name in files:
            if not name.endswith('.cmake'):
                continue
            path = os.path.join(root, name)
            with open(path) as stream:
                text = stream.read()
            match = pattern.search(text)
            if not match:
                continue
            old = match.group(0)
            text = text.replace(f'{old}/include/python{version}', paths['include'])
            text = text.replace(f'{old}/lib/python{version}/site-packages', paths['purelib'])
            text = text.replace(old, prefix)
            with open(path, 'w') as stream:
                stream.write(text)
            changed += 1
    print(f'patch_wheel_cmake: {changed} cmake files now name {sys.executable}')


if __name__ == '__main__':
    main(os.path.abspath(sys.argv[1]))

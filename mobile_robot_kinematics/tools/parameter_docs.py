"""
Write config/NODE.yaml, config/simulation.yaml and the site's tables from the ``Spec`` rows.

``python3 -m mobile_robot_kinematics.tools.parameter_docs [REPO]`` (``make docs``) rewrites
them; the docs test checks that the committed files equal what this writes.
"""

import os
import sys
import textwrap

from mobile_robot_kinematics.core.parameters import CONTROLLER_SPECS, SIMULATOR_SPECS
from mobile_robot_kinematics.ros import launch_plan, multirobot_plan

NODES = {'simulator': SIMULATOR_SPECS, 'controller': CONTROLLER_SPECS}
BEGIN, END = '<!-- parameters: {} -->', '<!-- /parameters -->'
# The launch files' argument tables: (marker, arguments, what a None default is, by name).
LAUNCHES = (
    ('launch arguments', launch_plan.ARGUMENTS,
     {'params_file': 'the installed `config/simulation.yaml`'}),
    ('multirobot launch arguments', multirobot_plan.ARGUMENTS,
     {name: f'the installed `{"/".join(path)}`'
      for name, path in multirobot_plan.DEFAULT_FILES.items()}),
)


def yaml_value(value):
    """Return a default as YAML text that rcl and PyYAML both read back as the same value."""
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, list):
        return '[' + ', '.join(yaml_value(item) for item in value) + ']'
    text = repr(value)
    mantissa, e, exponent = text.partition('e')
    if isinstance(value, float) and '.' not in mantissa:
        text = f'{mantissa}.0{e}{exponent}'  # YAML 1.1 reads 1e-06 as a string, 1.0e-06 not
    return text


def yaml_text(node):
    """Return the parameter file of ``node``: every parameter, its default, its description."""
    lines = [f'# Defaults of the {node} node (the values it declares), written from its',
             '# declarations by `make docs`. Use with:',
             f'#   ros2 run mobile_robot_kinematics {node} --ros-args --params-file '
             f'config/{node}.yaml',
             '/**:', '  ros__parameters:']
    for spec in NODES[node]:
        note = spec.description + (' Read-only: set it at start-up.' if spec.read_only else '')
        lines += textwrap.wrap(note, 95, initial_indent='    # ', subsequent_indent='    # ')
        lines.append(f'    {spec.name}: {yaml_value(spec.default)}')
    return '\n'.join(lines) + '\n'


def combined_yaml_text():
    """Return config/simulation.yaml: both nodes' defaults, by node name in any namespace."""
    lines = ['# Defaults of the simulator and the controller (the values they declare), written',
             '# from their declarations by `make docs`: the params_file of simulation.launch.py.']
    for node in NODES:
        lines.append(f'/**/{node}:')
        lines.append('  ros__parameters:')
        lines += [f'    {spec.name}: {yaml_value(spec.default)}' for spec in NODES[node]]
    return '\n'.join(lines) + '\n'


def markdown_table(node):
    """Return the table of ``node``'s parameters."""
    rows = ['| parameter | default | range / values | changes | meaning |',
            '|---|---|---|---|---|']
    for spec in NODES[node]:
        meaning = spec.description.replace('|', '\\|')
        rows.append(f'| `{spec.name}` | `{yaml_value(spec.default)}` | {spec.constraints} | '
                    f"{'read-only' if spec.read_only else 'live'} | {meaning} |")
    return '\n'.join(rows) + '\n'


def launch_table(arguments, files):
    """Return the table of a launch file's arguments (``files``: what None defaults are)."""
    rows = ['| argument | default | meaning |', '|---|---|---|']
    for name, default, description in arguments:
        shown = files[name] if default is None else '`' + (default or "''") + '`'
        rows.append(f'| `{name}` | {shown} | {description} |')
    return '\n'.join(rows) + '\n'


def _between(text, begin, end, body):
    head, rest = text.split(begin + '\n', 1)
    _, tail = rest.split(end, 1)
    return f'{head}{begin}\n{body}{end}{tail}'


PAGES = ('doc/reference/parameters.md', 'doc/reference/executables.md')  # hold the tables


def with_tables(text):
    """Return a page's text with every table between its markers rewritten."""
    for node in NODES:
        if BEGIN.format(node) in text:
            text = _between(text, BEGIN.format(node), END, markdown_table(node))
    for marker, arguments, files in LAUNCHES:
        begin, end = f'<!-- {marker} -->', f'<!-- /{marker} -->'
        if begin in text:
            text = _between(text, begin, end, launch_table(arguments, files))
    return text


def main(argv=None):
    """Rewrite config/*.yaml and the site's tables under the repository given (or '.')."""
    argv = sys.argv[1:] if argv is None else argv
    repo = argv[0] if argv else '.'
    for node in NODES:
        with open(os.path.join(repo, 'config', f'{node}.yaml'), 'w') as stream:
            stream.write(yaml_text(node))
    with open(os.path.join(repo, 'config', 'simulation.yaml'), 'w') as stream:
        stream.write(combined_yaml_text())
    for page in PAGES:
        path = os.path.join(repo, page)
        with open(path) as stream:
            text = with_tables(stream.read())
        with open(path, 'w') as stream:
            stream.write(text)


if __name__ == '__main__':
    main()

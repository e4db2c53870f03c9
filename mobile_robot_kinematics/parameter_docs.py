"""
Write config/NODE.yaml and the README's parameter tables from the nodes' ``Spec`` rows.

``python3 -m mobile_robot_kinematics.parameter_docs [REPO]`` (``make docs``) rewrites them; the
docs test checks that the committed files equal what this writes.
"""

import os
import sys
import textwrap

from mobile_robot_kinematics.node_parameters import CONTROLLER_SPECS, SIMULATOR_SPECS

NODES = {'simulator': SIMULATOR_SPECS, 'controller': CONTROLLER_SPECS}
BEGIN, END = '<!-- parameters: {} -->', '<!-- /parameters -->'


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


def markdown_table(node):
    """Return the README table of ``node``'s parameters."""
    rows = ['| parameter | default | range / values | changes | meaning |',
            '|---|---|---|---|---|']
    for spec in NODES[node]:
        meaning = spec.description.replace('|', '\\|')
        rows.append(f'| `{spec.name}` | `{yaml_value(spec.default)}` | {spec.constraints} | '
                    f"{'read-only' if spec.read_only else 'live'} | {meaning} |")
    return '\n'.join(rows) + '\n'


def readme_with_tables(text):
    """Return the README text with each node's table between its markers rewritten."""
    for node in NODES:
        begin = BEGIN.format(node)
        head, rest = text.split(begin + '\n', 1)
        _, tail = rest.split(END, 1)
        text = f'{head}{begin}\n{markdown_table(node)}{END}{tail}'
    return text


def main(argv=None):
    """Rewrite config/*.yaml and the README tables under the repository given (or '.')."""
    argv = sys.argv[1:] if argv is None else argv
    repo = argv[0] if argv else '.'
    for node in NODES:
        with open(os.path.join(repo, 'config', f'{node}.yaml'), 'w') as stream:
            stream.write(yaml_text(node))
    path = os.path.join(repo, 'README.md')
    with open(path) as stream:
        text = readme_with_tables(stream.read())
    with open(path, 'w') as stream:
        stream.write(text)


if __name__ == '__main__':
    main()

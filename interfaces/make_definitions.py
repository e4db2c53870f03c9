"""Write simulation_interfaces' .msg/.srv/.action files from the release's field tables (md)."""

import os
import re
import sys


def main(reference, out):
    """Parse every '## kind/Name' table of ``reference`` into out/kind/Name.kind."""
    text = open(reference).read()
    for match in re.finditer(r'^## (msg|srv|action)/(\w+)\n(.*?)(?=^## |\Z)', text, re.M | re.S):
        kind, name, body = match.groups()
        lines = []
        for row in re.findall(r'^\| (.*) \|$', body, re.M):
            cells = [c.strip() for c in row.split('|')]
            if cells[0] in ('type', '---') and cells[1] in ('name', '') and len(cells) == 3 \
                    and cells[0] == '---':
                lines.append('---')
                continue
            if cells[0] == 'type' or set(cells[0]) <= set('-'):
                continue
            field_type, field_name, value = cells
            if value.startswith('='):
                lines.append(f'{field_type} {field_name} = {value[1:].strip()}')
            elif value:
                lines.append(f'{field_type} {field_name} {value}')
            else:
                lines.append(f'{field_type} {field_name}')
        os.makedirs(os.path.join(out, kind), exist_ok=True)
        with open(os.path.join(out, kind, f'{name}.{kind}'), 'w') as stream:
            stream.write('\n'.join(lines) + '\n')


if __name__ == '__main__':
    main(sys.argv[1], sys.argv[2])

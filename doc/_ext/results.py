"""
A Sphinx directive that shows measured figures as a RESULTS.md file records them.

``{results} bench 7b`` renders section 7b of bench/RESULTS.md (``{results} robustness``: the
whole of test/robustness/RESULTS.md), under the line that says when and on what machine it was
measured. So no figure of a run is typed into a page: a new ``make bench`` changes the site.
"""

import os
import re

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

FILES = {'bench': 'bench/RESULTS.md', 'robustness': 'test/robustness/RESULTS.md'}


def sections(text):
    """Return (the 'Measured ...' / 'Run ...' line, {section id: (title, body lines)})."""
    found, current = {}, None
    when = next((line for line in text.splitlines()
                 if line.startswith(('Measured ', 'Run '))), '')
    for line in text.splitlines():
        match = re.match(r'## (\S+)\.? (.*)', line)
        if match:
            current = match.group(1).rstrip('.')
            found[current] = (match.group(2), [])
        elif current is not None:  # a subsection's heading becomes a bold line
            found[current][1].append(re.sub(r'^#{3,} (.*)', r'**\1**', line))
    return when, found


class Results(SphinxDirective):
    """``{results} FILE [SECTION ...]``: the sections (all when none) with their machine."""

    required_arguments = 1
    optional_arguments = 20

    def run(self):
        """Parse the sections' Markdown into the page."""
        key, wanted = self.arguments[0], self.arguments[1:]
        if key not in FILES:
            raise self.error(f'results: unknown file {key!r} (one of {", ".join(FILES)})')
        path = os.path.join(self.env.app.confdir, '..', FILES[key])
        self.env.note_dependency(os.path.abspath(path))
        with open(path) as stream:
            when, found = sections(stream.read())
        missing = [w for w in wanted if w not in found]
        if missing:
            raise self.error(f'results: {FILES[key]} has no section {", ".join(missing)} '
                             '(run make bench)')
        lines = [f'*{when.rstrip()}* ({FILES[key]})', '']
        if not found:  # a file of one table (the robustness campaign)
            with open(path) as stream:
                lines += [line for line in stream.read().splitlines()[1:]
                          if not line.startswith(('Measured ', 'Run '))]
        for name in wanted or list(found):
            title, body = found[name]
            lines += [f'**{name}. {title}**', ''] + body + ['']
        container = nodes.container(classes=['results'])
        self.state.nested_parse(StringList(lines, source=path), self.content_offset, container)
        return [container]


def setup(app):
    """Register the directive."""
    app.add_directive('results', Results)
    return {'parallel_read_safe': True, 'parallel_write_safe': True}

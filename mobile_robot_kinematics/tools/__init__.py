"""
The command-line tools: ``simulate`` (the lecture's offline run), the demo, plots, the docs.

Each tool is a module with a ``main()``; the installed executables reach them through
``entry_points``, which imports them lazily so that Ctrl-C during start-up exits quietly. For
the same reason the public names below are re-exported lazily (on first use).
"""

import importlib

_PUBLIC = {'animate_run': 'plotting', 'drift_figure': 'drift_demo', 'drift_run': 'drift_demo',
           'fleet_run': 'fleet_demo', 'plot_drift': 'plotting', 'plot_run': 'plotting'}
__all__ = sorted(_PUBLIC)


def __getattr__(name):
    """Import a public name's module on first use."""
    if name not in _PUBLIC:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    return getattr(importlib.import_module(f'{__name__}.{_PUBLIC[name]}'), name)

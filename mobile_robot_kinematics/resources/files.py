"""
Files read as any path may be: a device, a FIFO, a socket, a directory or a huge file.

A file is checked with ``stat`` before it is opened (a device is never opened), opened with
O_NONBLOCK (nothing waits) and checked again on the open descriptor (the path may have changed
in between), then read with a bounded read: only a regular file of at most its limit is read.
YAML is read only when small and flat: no aliases, no deep nesting, few values.
"""

import os
import stat

import yaml

MAX_DEPTH = 4  # a map document is a mapping of scalars and one list (origin)
MAX_NODES = 256  # values in a document: a map YAML has about 20, a spawn resource about 60
OPEN_FLAGS = os.O_RDONLY | os.O_NONBLOCK | getattr(os, 'O_CLOEXEC', 0) | \
    getattr(os, 'O_NOCTTY', 0)
KINDS = ((stat.S_ISDIR, 'a directory'), (stat.S_ISFIFO, 'a FIFO'),
         (stat.S_ISCHR, 'a character device'), (stat.S_ISBLK, 'a block device'),
         (stat.S_ISSOCK, 'a socket'))


class FileRefused(OSError):
    """A path that is not read: not a regular file, or over its size limit."""


def _check(info, limit):
    """Raise FileRefused unless ``info`` (a stat result) is a regular file of <= limit bytes."""
    if not stat.S_ISREG(info.st_mode):
        kind = next((name for test, name in KINDS if test(info.st_mode)), 'not a regular file')
        raise FileRefused(f'{kind}, not a regular file')
    if info.st_size > limit:
        raise FileRefused(f'{info.st_size} bytes, over the limit of {limit}')


def open_regular(path, limit):
    """
    Return a descriptor of ``path`` opened for reading, a regular file of at most limit bytes.

    Checked before it is opened (a device is never opened) and again on the open descriptor
    (the path may have changed in between); opened with O_NONBLOCK, so nothing waits.
    """
    _check(os.stat(path), limit)
    fd = os.open(path, OPEN_FLAGS)
    try:
        _check(os.fstat(fd), limit)
    except BaseException:
        os.close(fd)
        raise
    return fd


def read_file(path, limit):
    """Return the bytes of a regular file of at most ``limit`` bytes; OSError says why not."""
    fd = open_regular(path, limit)
    try:
        parts, left = [], limit + 1
        while left > 0:
            part = os.read(fd, min(left, 1 << 20))
            if not part:
                break
            parts.append(part)
            left -= len(part)
    finally:
        os.close(fd)
    if left <= 0:
        raise FileRefused(f'grew past the limit of {limit} bytes while it was read')
    return b''.join(parts)


def read_text(path, limit):
    """Return the UTF-8 text of a regular file of at most ``limit`` bytes."""
    return read_file(path, limit).decode('utf-8')


YAML_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)  # libyaml's parser where built
NESTS = (yaml.SequenceStartEvent, yaml.MappingStartEvent)
NESTS_END = (yaml.SequenceEndEvent, yaml.MappingEndEvent)


def read_yaml(text, max_nodes=MAX_NODES):
    """
    Parse YAML text as safe_load does, when it is small and flat; ValueError says why not.

    Its events are read first, and reading stops at an alias (``*name``), at nesting past
    MAX_DEPTH or past ``max_nodes`` nodes: nothing can expand, recurse or take long.
    """
    nodes = depth = 0
    for event in yaml.parse(text, Loader=YAML_LOADER):
        if isinstance(event, yaml.AliasEvent):
            raise ValueError('aliases (*name) are not read here')
        if isinstance(event, NESTS_END):
            depth -= 1
            continue
        if isinstance(event, NESTS + (yaml.ScalarEvent,)):
            nodes += 1
            if nodes > max_nodes:
                raise ValueError(f'more than {max_nodes} values: not a small document')
        if isinstance(event, NESTS):
            depth += 1
            if depth > MAX_DEPTH:
                raise ValueError(f'nested deeper than {MAX_DEPTH} levels')
    return yaml.load(text, Loader=YAML_LOADER)

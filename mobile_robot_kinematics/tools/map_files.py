"""
Map files: finding and reading a map as map_server does, writing one as map_saver does.

The core (``core.maps``) decodes nothing itself; these are the readers the simulator hands it.
Images are read by Pillow (PGM, PNG, and what else it decodes); a colour image is made gray by
luminance (ITU-R 601-2), as GraphicsMagick's GrayscaleType does for map_server.

Any path may name a device, a FIFO or a huge file, and any document may be built to blow up:
a file is opened without blocking and read only when it is a regular file of at most its limit
(``MAX_YAML_BYTES``, ``MAX_IMAGE_BYTES``), an image only when its header claims at most
``core.maps.MAX_CELLS`` pixels, and YAML without aliases, deep nesting or many values
(``MAX_DEPTH``, ``MAX_NODES``).
"""

import os
import stat
import warnings

from mobile_robot_kinematics.core import maps
import numpy as np
import yaml

MAX_YAML_BYTES = 1 << 20  # a map YAML is a dozen lines; a world list reads only the first part
# a pixel takes at most 4 bytes in any map image (RGBA, or 'nnn ' in a plain-text PGM)
MAX_IMAGE_BYTES = 4 * maps.MAX_CELLS + (1 << 20)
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


def read_text(path, limit=MAX_YAML_BYTES):
    """Return the UTF-8 text of a regular file of at most ``limit`` bytes."""
    return read_file(path, limit).decode('utf-8')


def resolve(uri):
    """Return the file of a world URI: a path, file://PATH or package://PKG/PATH."""
    if uri.startswith('file://'):
        return uri[len('file://'):]
    if uri.startswith('package://'):
        package, _, rest = uri[len('package://'):].partition('/')
        from ament_index_python.packages import (get_package_share_directory,
                                                 PackageNotFoundError)
        try:
            return os.path.join(get_package_share_directory(package), rest)
        except (PackageNotFoundError, ValueError):
            raise maps.MapError('RESOURCE_PARSE_ERROR', f'{uri}: no package {package!r} in '
                                'the ament index') from None
    return os.path.expanduser(uri)


def load(uri, resource_string=''):
    """Return the GridMap of a world URI or map YAML text; MapError says why not."""
    if len(resource_string) > MAX_YAML_BYTES:
        raise maps.MapError('RESOURCE_PARSE_ERROR', f'resource_string of {len(resource_string)} '
                            f'characters is over the limit of {MAX_YAML_BYTES}')
    path = resolve(uri) if uri else ''
    return maps.load_map(path, resource_string, read_text, read_yaml, read_image,
                         name=os.path.splitext(os.path.basename(path))[0] if path else '')


YAML_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)  # libyaml's parser where built
NESTS = (yaml.SequenceStartEvent, yaml.MappingStartEvent)
NESTS_END = (yaml.SequenceEndEvent, yaml.MappingEndEvent)


def read_yaml(text, max_nodes=MAX_NODES):
    """
    Parse YAML text as safe_load does, when it is small and flat; ValueError says why not.

    Its events are read first, and reading stops at an alias (*name), at nesting past MAX_DEPTH
    or past ``max_nodes`` nodes: nothing can expand, recurse or take long.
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


def read_image(path, max_cells=maps.MAX_CELLS):
    """
    Return (gray, alpha or None) of an image file as uint8 arrays, top row first.

    OSError when the file cannot be read (not a regular file, over MAX_IMAGE_BYTES); ValueError
    for anything its decoder says, and for a header that claims more than ``max_cells`` pixels
    (checked before a pixel is decoded, so nothing is allocated at the claimed size).
    """
    from PIL import Image
    stream = os.fdopen(open_regular(path, MAX_IMAGE_BYTES), 'rb')
    try:
        with warnings.catch_warnings():
            warnings.simplefilter('error', Image.DecompressionBombWarning)
            return _decode(Image, stream, max_cells)
    except ValueError:
        raise
    except Exception as error:  # noqa: B902 - whatever the decoder raises, the file is bad
        raise ValueError(f'{type(error).__name__}: {str(error)[:200]}') from None
    finally:
        stream.close()


def _decode(Image, stream, max_cells):
    with Image.open(stream) as image:
        width, height = image.size
        if width * height > max_cells:
            raise ValueError(f'{width} x {height} pixels, over the limit of {max_cells} cells')
        if image.mode in ('I', 'I;16', 'I;16B', 'I;16L', 'F'):
            raise ValueError(f'{image.mode} pixels: map images have 8-bit channels')
        image.load()
        has_alpha = image.mode in ('RGBA', 'LA', 'PA') or 'transparency' in image.info
        gray = np.asarray(image.convert('L'), dtype=np.uint8)
        alpha = (np.asarray(image.convert('RGBA'), dtype=np.uint8)[:, :, 3]
                 if has_alpha else None)
    return gray, alpha


def write_map(yaml_path, cells, resolution, origin, image_name=None):
    """
    Write cells (int8, bottom row first: 100 occupied, 0 free, -1 unknown) as map_saver does.

    A trinary PGM (occupied 0, free 254, unknown 205) and its YAML (negate 0, occupied_thresh
    0.65, free_thresh 0.196: map_saver's fixed trinary thresholds); returns the image's path.
    """
    from PIL import Image
    cells = np.asarray(cells)
    pixels = np.full(cells.shape, 205, dtype=np.uint8)
    pixels[cells == 0] = 254
    pixels[cells == 100] = 0
    image_name = image_name or os.path.splitext(os.path.basename(yaml_path))[0] + '.pgm'
    image_path = os.path.join(os.path.dirname(os.path.abspath(yaml_path)), image_name)
    Image.fromarray(pixels[::-1]).save(image_path)
    with open(yaml_path, 'w', encoding='utf-8') as stream:
        stream.write(f'image: {image_name}\nmode: trinary\nresolution: {resolution}\n'
                     f'origin: [{origin[0]}, {origin[1]}, {origin[2]}]\nnegate: 0\n'
                     'occupied_thresh: 0.65\nfree_thresh: 0.196\n')
    return image_path

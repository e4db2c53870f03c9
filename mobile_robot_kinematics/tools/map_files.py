"""
Map files: finding and reading a map as map_server does, writing one as map_saver does.

The core (``core.maps``) decodes nothing itself; these are the readers the simulator hands it.
Images are read by Pillow (PGM, PNG, and what else it decodes); a colour image is made gray by
luminance (ITU-R 601-2), as GraphicsMagick's GrayscaleType does for map_server.
"""

import os

from mobile_robot_kinematics.core import maps
import numpy as np
import yaml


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
    path = resolve(uri) if uri else ''
    return maps.load_map(path, resource_string, read_yaml, read_image,
                         name=os.path.splitext(os.path.basename(path))[0] if path else '')


def read_yaml(text):
    """Parse YAML text (safe_load)."""
    return yaml.safe_load(text)


def read_image(path):
    """Return (gray, alpha or None) of an image file as uint8 arrays, top row first."""
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(path) as image:
            image.load()
            has_alpha = image.mode in ('RGBA', 'LA', 'PA') or 'transparency' in image.info
            if image.mode in ('I', 'I;16', 'I;16B', 'F'):
                raise ValueError(f'{image.mode} pixels: map images have 8-bit channels')
            gray = np.asarray(image.convert('L'), dtype=np.uint8)
            alpha = (np.asarray(image.convert('RGBA'), dtype=np.uint8)[:, :, 3]
                     if has_alpha else None)
    except UnidentifiedImageError as error:
        raise ValueError(str(error)) from None
    except (SyntaxError, EOFError) as error:  # Pillow's words for a truncated or bad file
        raise ValueError(f'{type(error).__name__}: {error}') from None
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

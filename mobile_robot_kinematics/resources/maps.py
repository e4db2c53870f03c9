"""
Map files: a map read as nav2_map_server reads it, written as map_saver writes one.

The core (``core.maps``) opens and decodes nothing itself; these are the readers it is handed.
Images are read by Pillow (PGM, PNG, and what else it decodes); a colour image is made gray by
luminance (ITU-R 601-2), as GraphicsMagick's GrayscaleType does for map_server. A map YAML is a
regular file of at most ``MAX_YAML_BYTES``, an image one of at most ``MAX_IMAGE_BYTES`` whose
header claims at most ``core.maps.MAX_CELLS`` pixels (``files`` says how files are read).
"""

import os
import warnings

from mobile_robot_kinematics.core import maps
from mobile_robot_kinematics.resources.files import open_regular, read_text, read_yaml
from mobile_robot_kinematics.resources.uris import resolve
import numpy as np

MAX_YAML_BYTES = 1 << 20  # a map YAML is a dozen lines; a resource_string likewise
# a pixel takes at most 4 bytes in any map image (RGBA, or 'nnn ' in a plain-text PGM)
MAX_IMAGE_BYTES = 4 * maps.MAX_CELLS + (1 << 20)


def load(uri, resource_string=''):
    """Return the GridMap of a world URI or map YAML text; MapError says why not."""
    if len(resource_string) > MAX_YAML_BYTES:
        raise maps.MapError('RESOURCE_PARSE_ERROR', f'resource_string of {len(resource_string)} '
                            f'characters is over the limit of {MAX_YAML_BYTES}')
    path = resolve(uri) if uri else ''
    return maps.load_map(path, resource_string, read_map_yaml, read_yaml, read_image)


def read_map_yaml(path):
    """Return the text of a map YAML file (a regular file of at most MAX_YAML_BYTES)."""
    return read_text(path, MAX_YAML_BYTES)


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

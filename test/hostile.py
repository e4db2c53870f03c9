"""
Hostile worlds, made on the spot: what any node on the graph could name in a load_world.

``files(folder)`` writes them and returns ``Case`` rows: the uri (or the YAML text), the
LoadWorld result code each must get, and words its one-line message must hold. The core tests,
the node tests, the start-up tests and the robustness campaign all try the same rows.
"""

from collections import namedtuple
import os
import socket
import struct
import zlib

Case = namedtuple('Case', 'name uri text code words')
GIB = 1 << 30
FIELDS = 'origin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n'


def map_yaml(image, resolution='0.05', extra=''):
    """Return a map YAML's text (map_saver's fields) naming ``image``."""
    return f'image: {image}\nresolution: {resolution}\n{FIELDS}{extra}'


def png(width, height, data=b''):
    """Return an 8-bit gray PNG whose header claims width x height (its pixels: ``data``)."""
    def chunk(kind, body):
        return (struct.pack('>I', len(body)) + kind + body
                + struct.pack('>I', zlib.crc32(kind + body) & 0xffffffff))
    header = struct.pack('>IIBBBBB', width, height, 8, 0, 0, 0, 0)
    return (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', header) + chunk(b'IDAT', zlib.compress(data))
            + chunk(b'IEND', b''))


def laughs(levels=30):
    """Return YAML whose aliases expand to 2^levels values (a 'billion laughs')."""
    lines = ['a0: &a0 [x, x]']
    lines += [f'a{k}: &a{k} [*a{k - 1}, *a{k - 1}]' for k in range(1, levels)]
    return map_yaml('m.png', extra='\n'.join(lines) + f'\norigin2: *a{levels - 1}\n')


def texts():
    """Return the cases that are YAML text alone (a uri's file, or a resource_string)."""
    wide = map_yaml('m.png') + ''.join(f'k{k}: {k}\n' for k in range(20000))
    return [
        Case('aliases', '', laughs(), 'RESOURCE_PARSE_ERROR', 'aliases'),
        Case('deep', '', '[' * 5000 + ']' * 5000, 'RESOURCE_PARSE_ERROR', 'not YAML'),
        Case('nested', '', map_yaml('m.png', extra='x: [[[[[[1]]]]]]\n'),
             'RESOURCE_PARSE_ERROR', 'nested deeper'),
        Case('wide', '', wide, 'RESOURCE_PARSE_ERROR', 'more than 256 values'),
        Case('long value', '', map_yaml('m.png', resolution='x' * 100000),
             'RESOURCE_PARSE_ERROR', 'must be a number'),
        Case('inf resolution', '', map_yaml('m.png', resolution='.inf'),
             'RESOURCE_PARSE_ERROR', 'positive, finite'),
        Case('nan origin', '', map_yaml('m.png').replace('[0.0, 0.0, 0.0]', '[.nan, 0, 0]'),
             'RESOURCE_PARSE_ERROR', 'finite'),
    ]


def files(folder):
    """Write the hostile files into ``folder``; return every case (files and texts)."""
    def path(name):
        return os.path.join(folder, name)

    def write(name, data):
        with open(path(name), 'wb') as stream:
            stream.write(data if isinstance(data, bytes) else data.encode())
        return path(name)

    def sparse(name, size):
        with open(path(name), 'wb') as stream:
            stream.truncate(size)
        return path(name)

    os.mkfifo(path('fifo.yaml'))
    os.mkfifo(path('fifo.png'))
    os.mkdir(path('folder.yaml'))
    listener = socket.socket(socket.AF_UNIX)
    listener.bind(path('socket.yaml'))
    listener.close()  # the socket file stays: nothing listens, and a stat says what it is
    sparse('huge.yaml', 8 * GIB)
    sparse('huge.png', 8 * GIB)
    write('bomb.png', png(100000, 100000))     # over Pillow's own limit: it raises
    write('warned.png', png(12000, 12000))     # over Pillow's warning limit, under its error
    write('large.pgm', b'P5\n9000 9000\n255\n')  # under Pillow's limits, over ours
    write('truncated.png', png(4000, 4000, bytes(1000)))
    write('m.png', png(2, 2, bytes(2 * 3)))
    cases = [
        Case('fifo', path('fifo.yaml'), '', 'RESOURCE_PARSE_ERROR', 'a FIFO'),
        Case('device', '/dev/zero', '', 'RESOURCE_PARSE_ERROR', 'a character device'),
        Case('directory', path('folder.yaml'), '', 'RESOURCE_PARSE_ERROR', 'a directory'),
        Case('socket', path('socket.yaml'), '', 'RESOURCE_PARSE_ERROR', 'a socket'),
        Case('huge file', path('huge.yaml'), '', 'RESOURCE_PARSE_ERROR', 'over the limit'),
        Case('not UTF-8', write('latin.yaml', b'image: \xe9\xff.png\n'), '',
             'RESOURCE_PARSE_ERROR', 'cannot be read'),
        Case('extent', write('extent.yaml', map_yaml('m.png', resolution='1e308').replace(
            '[0.0, 0.0, 0.0]', '[1e308, 0, 0]')), '', 'RESOURCE_PARSE_ERROR', 'reaches past'),
    ]
    for name, image, code, words in (
            ('image a device', '/dev/zero', 'MISSING_ASSETS', 'a character device'),
            ('image a FIFO', path('fifo.png'), 'MISSING_ASSETS', 'a FIFO'),
            ('image huge', path('huge.png'), 'MISSING_ASSETS', 'over the limit'),
            ('image bomb', path('bomb.png'), 'UNSUPPORTED_ASSETS', 'DecompressionBomb'),
            ('image warned', path('warned.png'), 'UNSUPPORTED_ASSETS', 'DecompressionBomb'),
            ('image large', path('large.pgm'), 'UNSUPPORTED_ASSETS', 'over the limit'),
            ('image truncated', path('truncated.png'), 'UNSUPPORTED_ASSETS', 'decoded')):
        yaml_name = name.replace(' ', '_') + '.yaml'
        cases.append(Case(name, write(yaml_name, map_yaml(image)), '', code, words))
    for case in texts():
        cases.append(case._replace(uri=write(case.name.replace(' ', '_') + '.yaml',
                                             case.text), text=''))
    return cases


def accepted(folder):
    """Return [(uri, resolution)] of maps map_server loads that PyYAML alone reads wrongly."""
    with open(os.path.join(folder, 'm.png'), 'wb') as stream:
        stream.write(png(2, 2, bytes(2 * 3)))
    found = []
    for name, value, expected in (('tiny', '1e-12', 1e-12), ('exponent', '5e-2', 0.05),
                                  ('quoted', '"0.05"', 0.05), ('unsigned', '1.0e5', 1.0e5)):
        path = os.path.join(folder, name + '.yaml')
        with open(path, 'w') as stream:
            stream.write(map_yaml('m.png', resolution=value).replace(
                '[0.0, 0.0, 0.0]', "['-1e-3', 2, 0]"))
        found.append((path, expected))
    return found

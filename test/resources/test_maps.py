"""Maps read as nav2_map_server reads them: every YAML field, every mode, every refusal."""

import os

from helpers import REPO
from mobile_robot_kinematics.core import maps
from mobile_robot_kinematics.resources import files, maps as map_files
from mobile_robot_kinematics.tools import worlds
import numpy as np
from PIL import Image
import pytest


GRAYS = np.array([[0, 50, 100, 127, 128, 200, 205, 254, 255]], dtype=np.uint8)


def write(folder, pixels=None, name='m', **fields):
    """Write a map YAML (the given fields over map_saver's) and its image; return the YAML."""
    doc = {'image': f'{name}.png', 'resolution': 0.1, 'origin': [1.0, -2.0, 0.0], 'negate': 0,
           'occupied_thresh': 0.65, 'free_thresh': 0.196}
    doc.update(fields)
    if pixels is not None:
        Image.fromarray(np.asarray(pixels, dtype=np.uint8)).save(
            os.path.join(folder, doc['image']))
    path = os.path.join(folder, f'{name}.yaml')
    with open(path, 'w') as stream:
        for key, value in doc.items():
            if value is not None:
                stream.write(f'{key}: {value}\n')
    return path


def load(path):
    return maps.load_map(path, '', map_files.read_map_yaml, files.read_yaml,
                         map_files.read_image)


def map_server_cell(gray, mode, negate, occupied, free, alpha=255):
    """map_server's rule for one pixel (Jazzy 1.3.13, map_io.cpp), written out by hand."""
    if mode == 'raw':
        return gray if gray <= 100 else -1
    p = np.float32(gray) / np.float32(255.0)
    occ = p if negate else np.float32(1.0) - p
    if alpha < 255:
        return -1
    if occ >= np.float32(occupied):
        return 100
    if occ <= np.float32(free):
        return 0
    if mode == 'scale':
        value = (occ - np.float32(free)) / (np.float32(occupied) - np.float32(free)) * 100
        return int(np.floor(value + np.float32(0.5)))
    return -1


@pytest.mark.parametrize('mode', ['trinary', 'scale', 'raw'])
@pytest.mark.parametrize('negate', [0, 1])
def test_every_mode_and_negate_give_map_servers_values(tmp_path, mode, negate):
    grid = load(write(tmp_path, GRAYS, mode=mode, negate=negate))
    expected = [map_server_cell(int(g), mode, negate, 0.65, 0.196) for g in GRAYS[0]]
    assert grid.data[0].tolist() == expected
    if mode == 'trinary' and not negate:  # map_saver's shades: 0 occupied, 205 unknown, 254 free
        assert [expected[i] for i in (0, 6, 7)] == [100, -1, 0]


def test_scale_rounds_halves_away_from_zero_and_thresholds_are_inclusive(tmp_path):
    # occ = 1 - g / 255; free 0.2 and occupied 0.6 put g = 153 (occ 0.4) at exactly 50
    grid = load(write(tmp_path, [[153, 102, 204]], mode='scale', occupied_thresh=0.6,
                      free_thresh=0.2))
    expected = [map_server_cell(g, 'scale', 0, 0.6, 0.2) for g in (153, 102, 204)]
    assert grid.data[0].tolist() == expected
    assert expected[1] == 100 and expected[2] == 0  # occ 0.6 and 0.2: the thresholds themselves


def test_alpha_makes_unknown_in_trinary_and_scale_not_in_raw(tmp_path):
    rgba = np.zeros((1, 3, 4), np.uint8)
    rgba[0, :, 3] = [255, 254, 0]  # opaque, nearly, transparent; all black
    for mode, expected in (('trinary', [100, -1, -1]), ('scale', [100, -1, -1]),
                           ('raw', [0, 0, 0])):
        grid = load(write(tmp_path, rgba, mode=mode))
        assert grid.data[0].tolist() == expected, mode


def test_rows_bottom_first_origin_and_resolution(tmp_path):
    image = np.full((3, 4), 254, np.uint8)
    image[0, 3] = 0   # top-right pixel
    image[2, 0] = 0   # bottom-left pixel
    grid = load(write(tmp_path, image, origin=[1.0, -2.0, 0.5], resolution=0.25))
    assert grid.data.shape == (3, 4) and grid.resolution == 0.25
    assert grid.origin == (1.0, -2.0, 0.5)
    assert grid.data[0, 0] == 100 and grid.data[2, 3] == 100 and grid.data.sum() == 200
    # a point half a cell into cell (0, 0) along the rotated axes
    c, s = np.cos(0.5), np.sin(0.5)
    gx, gy = grid.to_grid(1.0 + 0.125 * (c - s), -2.0 + 0.125 * (s + c))
    assert np.allclose([gx, gy], [0.5, 0.5])


def test_the_image_path_is_relative_to_the_yaml_and_absolute_paths_work(tmp_path):
    sub = tmp_path / 'maps'
    sub.mkdir()
    write(sub, [[0, 254]])
    os.rename(sub / 'm.yaml', tmp_path / 'other.yaml')
    with pytest.raises(maps.MapError) as refused:
        load(str(tmp_path / 'other.yaml'))
    assert refused.value.code == 'MISSING_ASSETS'
    path = write(tmp_path, None, image=str(sub / 'm.png'))
    assert load(path).data.tolist() == [[100, 0]]


def test_negate_may_be_a_boolean_and_mode_defaults_to_trinary(tmp_path):
    grid = load(write(tmp_path, [[0, 254, 205]], negate='false', mode=None))
    assert grid.data[0].tolist() == [100, 0, -1]


REFUSALS = [
    ({'resolution': 0}, 'RESOURCE_PARSE_ERROR', 'resolution'),
    ({'resolution': -0.05}, 'RESOURCE_PARSE_ERROR', 'resolution'),
    ({'resolution': '.nan'}, 'RESOURCE_PARSE_ERROR', 'resolution'),
    ({'origin': [0.0, 0.0]}, 'RESOURCE_PARSE_ERROR', 'origin'),
    ({'origin': None}, 'RESOURCE_PARSE_ERROR', 'origin'),
    ({'free_thresh': 0.7}, 'RESOURCE_PARSE_ERROR', 'thresholds'),
    ({'occupied_thresh': 1.5}, 'RESOURCE_PARSE_ERROR', 'thresholds'),
    ({'free_thresh': 'low'}, 'RESOURCE_PARSE_ERROR', 'free_thresh'),
    ({'negate': 2}, 'RESOURCE_PARSE_ERROR', 'negate'),
    ({'mode': 'fuzzy'}, 'UNSUPPORTED_ELEMENTS', 'fuzzy'),
    ({'image': 'absent.png'}, 'MISSING_ASSETS', 'absent.png'),
]


@pytest.mark.parametrize('fields,code,words', REFUSALS)
def test_each_bad_field_is_refused_with_its_code_and_name(tmp_path, fields, code, words):
    path = write(tmp_path, None if 'image' in fields else [[0, 254]], **fields)
    with pytest.raises(maps.MapError) as refused:
        load(path)
    assert refused.value.code == code and words in str(refused.value)


def test_files_that_are_not_maps(tmp_path):
    cases = []
    not_yaml = tmp_path / 'broken.yaml'
    not_yaml.write_text('image: [unclosed\n')
    cases.append((str(not_yaml), '', 'RESOURCE_PARSE_ERROR'))
    urdf = tmp_path / 'robot.yaml'
    urdf.write_text('drive: differential\n')
    cases.append((str(urdf), '', 'UNSUPPORTED_FORMAT'))
    cases.append((str(tmp_path / 'nowhere.yaml'), '', 'RESOURCE_PARSE_ERROR'))
    garbage = write(tmp_path, None, name='g', image='g.png')
    (tmp_path / 'g.png').write_bytes(b'not an image at all')
    cases.append((garbage, '', 'UNSUPPORTED_ASSETS'))
    cases.append(('', '', 'NO_RESOURCE'))
    cases.append(('', 'just a string', 'UNSUPPORTED_FORMAT'))
    for path, text, code in cases:
        with pytest.raises(maps.MapError) as refused:
            maps.load_map(path, text, map_files.read_map_yaml, files.read_yaml,
                          map_files.read_image)
        assert refused.value.code == code, (path, text, str(refused.value))
        assert str(refused.value).count('\n') == 0


def test_a_resource_string_with_an_absolute_image(tmp_path):
    write(tmp_path, [[0, 254]])
    text = (f'image: {tmp_path / "m.png"}\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 0\n'
            'occupied_thresh: 0.65\nfree_thresh: 0.196\n')
    grid = maps.load_map('', text, map_files.read_map_yaml, files.read_yaml,
                         map_files.read_image)
    assert grid.data.tolist() == [[100, 0]] and grid.resource_string == text and not grid.uri


def test_written_maps_read_back_unchanged(tmp_path):
    cells = np.array([[0, 100, -1], [-1, 0, 100]], np.int8)
    map_files.write_map(str(tmp_path / 'w.yaml'), cells, 0.05, (1.0, 2.0, 0.0))
    grid = load(str(tmp_path / 'w.yaml'))
    assert grid.data.tolist() == cells.tolist() and grid.origin == (1.0, 2.0, 0.0)


def test_the_shipped_worlds_are_what_their_tool_draws(tmp_path):
    assert worlds.main([str(tmp_path)]) == 0
    shipped = os.path.join(REPO, 'worlds')
    for name in worlds.WORLDS:
        for ext in ('.yaml', '.pgm'):
            with open(tmp_path / (name + ext), 'rb') as new, \
                    open(os.path.join(shipped, name + ext), 'rb') as old:
                assert new.read() == old.read(), name + ext
        grid = load(os.path.join(shipped, name + '.yaml'))
        # the launched robots' start cells (the default grid from the origin) are free
        gx, gy = grid.to_grid(0.0, 0.0)
        assert grid.data[int(gy), int(gx)] == 0


def test_clearance_is_the_chebyshev_distance_to_the_nearest_occupied_cell():
    occupied = np.zeros((9, 11), bool)
    occupied[4, 5] = True
    occupied[0, 0] = True
    got = maps.chebyshev_clearance(occupied, 64)
    rows, cols = np.indices(occupied.shape)
    expected = np.minimum(np.maximum(abs(rows - 4), abs(cols - 5)),
                          np.maximum(rows, cols))
    assert (got == expected).all()
    assert (maps.chebyshev_clearance(occupied, 3) == np.minimum(expected, 3)).all()
    assert (maps.chebyshev_clearance(np.zeros((4, 4), bool), 5) == 5).all()

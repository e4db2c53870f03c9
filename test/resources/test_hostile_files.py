"""Hostile map files and documents: each refused in one short line, at once, nothing read whole."""

import os
import resource
import threading

import hostile
from mobile_robot_kinematics import resources as map_files
from mobile_robot_kinematics.core import maps
import pytest


def load_bounded(uri, text='', seconds=10.0):
    """Return what resources.load gives (its MapError too), failing if it blocks for long."""
    outcome = []

    def run():
        try:
            outcome.append(map_files.load(uri, text))
        except maps.MapError as error:
            outcome.append(error)
    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(seconds)
    assert not worker.is_alive(), f'{uri or text[:40]!r}: still loading after {seconds} s'
    return outcome[0]


@pytest.fixture(scope='module')
def cases(tmp_path_factory):
    """Write the hostile files once for the module."""
    return hostile.files(str(tmp_path_factory.mktemp('hostile')))


def test_every_hostile_file_is_refused_in_one_short_line(cases):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for case in cases:
        refused = load_bounded(case.uri, case.text)
        assert isinstance(refused, maps.MapError), case.name
        message = str(refused)
        assert refused.code == case.code, (case.name, message)
        assert case.words in message, (case.name, message)
        assert '\n' not in message and len(message) < 600, (case.name, len(message))
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert grown_mb < 50, f'reading the hostile files took {grown_mb:.0f} MB more'


def test_the_yaml_cases_are_refused_as_resource_strings_too():
    for case in hostile.texts():
        refused = load_bounded('', case.text)
        assert refused.code == case.code and case.words in str(refused), (case.name, refused)
    refused = load_bounded('', 'image: m.png\n' + '#' * (2 << 20))
    assert refused.code == 'RESOURCE_PARSE_ERROR' and 'over the limit' in str(refused)


def test_numbers_are_read_as_map_server_reads_them(tmp_path):
    for path, resolution in hostile.accepted(str(tmp_path)):
        grid = map_files.load(path)
        assert grid.resolution == resolution and grid.origin == (-1e-3, 2.0, 0.0), path
    assert maps.as_double('1e-12') == 1e-12 and maps.as_double('+.5') == 0.5
    assert maps.as_double('-.Inf') == float('-inf') and maps.as_double('.NaN') != 0.0
    for text in ('1e', 'e5', '0x10', '1_0', 'inf', '1.5.2', '', '١٢'):  # yaml-cpp reads none
        assert maps.as_double(text) is None, text
    assert maps.as_double(True) is None


def test_a_read_stops_at_its_limit_and_checks_the_open_descriptor(tmp_path):
    path = tmp_path / 'six.txt'
    path.write_bytes(b'123456')
    assert map_files.read_file(str(path), 6) == b'123456'
    with pytest.raises(map_files.FileRefused, match='over the limit of 5'):
        map_files.read_file(str(path), 5)
    with pytest.raises(FileNotFoundError):
        map_files.read_file(str(tmp_path / 'none'), 5)
    fd = map_files.open_regular(str(path), 6)
    try:
        assert os.get_blocking(fd) is False  # O_NONBLOCK: nothing it reads can wait
    finally:
        os.close(fd)


def test_yaml_documents_are_read_only_when_small_and_flat():
    assert map_files.read_yaml('a: [1, 2]\nb: {c: 3}\n') == {'a': [1, 2], 'b': {'c': 3}}
    for text, words in ((hostile.laughs(5), 'aliases'), ('a: &x 1\nb: *x\n', 'aliases'),
                        ('[[[[[1]]]]]', 'nested'), ('[' + '1, ' * 300 + ']', 'more than')):
        with pytest.raises(ValueError, match=words):
            map_files.read_yaml(text)


def test_an_image_within_the_limits_still_decodes(tmp_path):
    (tmp_path / 'm.png').write_bytes(hostile.png(2, 2, b'\x00\x00\xff\x00\xff\x00'))
    gray, alpha = map_files.read_image(str(tmp_path / 'm.png'))
    assert gray.tolist() == [[0, 255], [255, 0]] and alpha is None
    with pytest.raises(ValueError, match='over the limit of 3 cells'):
        map_files.read_image(str(tmp_path / 'm.png'), max_cells=3)


def test_a_grid_over_the_cell_limit_or_with_no_finite_extent_is_refused():
    with pytest.raises(maps.MapError, match='over the limit'):
        maps.check_extent(maps.MAX_CELLS + 1, 1, 0.05, (0.0, 0.0), 'g')
    with pytest.raises(maps.MapError, match='reaches past'):
        maps.check_extent(10, 10, 1e308, (1e308, 0.0), 'g')
    for resolution, origin in ((0.0, (0, 0, 0)), (float('nan'), (0, 0, 0)),
                               (0.1, (float('inf'), 0, 0))):
        with pytest.raises(maps.MapError):
            maps.grid_from_cells([[0, 0]], resolution, origin)

"""The installed simulator started on a hostile world: one line and exit 2, never a traceback."""

from helpers import run_installed
import hostile


STARTS = ('fifo', 'device', 'huge file', 'image bomb', 'aliases')


def test_a_hostile_world_at_start_up_is_one_line_and_exit_2(tmp_path):
    cases = {case.name: case for case in hostile.files(str(tmp_path))}
    for name in STARTS:
        code, _, err = run_installed('simulator', '--ros-args', '-p',
                                     f'world:={cases[name].uri}', timeout=60)
        lines = err.strip().splitlines()
        assert code == 2, (name, err)
        assert len(lines) == 1 and "parameter 'world'" in lines[0], (name, err)
        assert cases[name].words in lines[0] and 'Traceback' not in err, (name, err)

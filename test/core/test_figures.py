"""The site's images are what the current code draws: their plotted data, not their pixels."""

import os

from helpers import REPO
from mobile_robot_kinematics.tools import figures
from PIL import Image
import pytest


@pytest.mark.parametrize('name', sorted(figures.FIGURES))
def test_committed_image_has_todays_plotted_data(name):
    """Each doc/figures/NAME.png carries the digest of the data the code computes now."""
    path = os.path.join(REPO, figures.FOLDER, f'{name}.png')
    with Image.open(path) as image:
        committed = image.text.get(figures.KEY)
    assert committed == figures.data_digest(name), f'{path} is stale: run make figures'


def test_every_image_of_the_site_is_made_by_make_figures():
    """No image under doc/ that make figures does not draw."""
    images = {name for root, _, names in os.walk(os.path.join(REPO, 'doc'))
              if '_build' not in root
              for name in names if name.endswith(('.png', '.gif', '.jpg', '.svg'))}
    assert images == {f'{name}.png' for name in figures.FIGURES}


def test_the_digest_tells_data_apart():
    """A change in the last plotted nanometre changes the digest; below it, not."""
    import numpy as np
    base = np.linspace(0.0, 1.0, 11)
    assert figures.digest(base) == figures.digest(base + 1e-12)
    assert figures.digest(base) != figures.digest(base + 2e-9)
    assert figures.digest(base) != figures.digest(base.reshape(1, 11))

"""Finding the built-in engine's parameters file: which failures mean "look elsewhere"."""

from pathlib import Path

import ament_index_python.packages as packages
from mount_analysis import params
import pytest


@pytest.mark.parametrize('failure', [
    packages.PackageNotFoundError('mount_analysis'),
    OSError("Environment variable 'AMENT_PREFIX_PATH' is not set or empty"),
])
def test_not_an_ament_install_falls_back_to_the_other_places(monkeypatch, failure):
    """Not in the ament index, or no AMENT_PREFIX_PATH: the file is found next to the sources."""
    def lookup(name):
        raise failure

    monkeypatch.setattr(packages, 'get_package_share_directory', lookup)
    path = params.default_config_path()
    assert path.name == 'v6_diesel.yaml' and path.is_file()
    assert path.parent == Path(params.__file__).resolve().parents[1] / 'config' or \
        'share' in path.parts


def test_an_unexpected_error_in_the_lookup_is_not_swallowed(monkeypatch):
    """A failure that is not "not installed there" (a bug) propagates."""
    def lookup(name):
        raise TypeError('a bug in the lookup')

    monkeypatch.setattr(packages, 'get_package_share_directory', lookup)
    with pytest.raises(TypeError, match='a bug'):
        params.default_config_path()

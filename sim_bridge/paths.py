"""Where the package's data lives: a source checkout, a pip install (editable or not)
or a colcon install.

Data folders (`config/`, `policies/`, `launch/`) are installed under `share/sdac_ros`;
the MJCF models ship inside the `sim_bridge` Python package (`sim_bridge/models`).
Set `SDAC_ROS_SHARE` to point at another share folder.
"""
from __future__ import annotations

import os
import sys
from functools import lru_cache
from pathlib import Path

__all__ = ['share_dir', 'config_dir', 'robots_dir', 'policies_dir', 'models_dir']

PACKAGE = 'sdac_ros'


def _is_share(path: Path) -> bool:
    return (path / 'config' / 'robots').is_dir()


@lru_cache(maxsize=None)
def share_dir() -> Path:
    """The folder that holds config/, policies/ and launch/."""
    env = os.environ.get('SDAC_ROS_SHARE')
    if env:
        if not _is_share(Path(env)):
            raise FileNotFoundError(f'SDAC_ROS_SHARE={env} has no config/robots folder')
        return Path(env)
    checkout = Path(__file__).resolve().parents[1]
    if _is_share(checkout) and (checkout / 'package.xml').is_file():
        return checkout
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory(PACKAGE)))
    except Exception:  # ament_index_python missing or package not registered
        pass
    candidates.append(Path(sys.prefix) / 'share' / PACKAGE)
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / 'share' / PACKAGE)
    for path in candidates:
        if _is_share(path):
            return path
    raise FileNotFoundError(
        'cannot find the sdac_ros data folder (config/robots); looked in '
        + ', '.join(str(c) for c in [checkout, *candidates]) + '; set SDAC_ROS_SHARE')


def config_dir() -> Path:
    return share_dir() / 'config'


def robots_dir() -> Path:
    return config_dir() / 'robots'


def policies_dir() -> Path:
    return share_dir() / 'policies'


def models_dir() -> Path:
    return Path(__file__).resolve().parent / 'models'

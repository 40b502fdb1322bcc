"""`colcon build` of a copy of the package: it must build as ament_python, register itself in
the ament index, and install every executable where `ros2 run sdac_ros <exe>` looks for it
(`<prefix>/lib/sdac_ros`, prefix from `ament_index_python.get_package_prefix`).

The ros2 CLI is not on PyPI, so the test checks exactly what `ros2 run` relies on.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXECUTABLES = ('sim_bridge_node', 'policy_node', 'train_node', 'record_node', 'analyze')
# What a source checkout holds besides the package itself; none of it is copied.
IGNORED = ('.venv', '.git', 'build', 'install', 'log', 'runs', '__pycache__', '*.egg-info',
           '.pytest_cache', '*.pyc', 'bags')


def _colcon() -> list[str]:
    exe = shutil.which('colcon') or str(Path(sys.executable).with_name('colcon'))
    if not Path(exe).is_file():
        pytest.skip('colcon is not installed (pip install colcon-core colcon-ros)')
    return [exe]


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory) -> Path:
    """Build a copy of the checkout with colcon; returns the workspace folder."""
    ws = tmp_path_factory.mktemp('colcon_ws')
    shutil.copytree(ROOT, ws / 'src' / 'sdac_ros', ignore=shutil.ignore_patterns(*IGNORED))
    colcon = _colcon()
    help_text = subprocess.run(colcon + ['build', '--help'], capture_output=True, text=True,
                               cwd=ws, timeout=60).stdout
    # --packages-select needs colcon-package-selection, which colcon-ros does not pull in;
    # --base-paths pointing at the copy alone selects the same single package.
    select = ['--packages-select', 'sdac_ros'] if '--packages-select' in help_text else []
    cmd = colcon + ['--log-base', 'log', 'build', '--base-paths', 'src',
                    '--build-base', 'build', '--install-base', 'install',
                    '--event-handlers', 'console_direct-', *select]
    env = {k: v for k, v in os.environ.items()
           if k not in ('AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH')}
    proc = subprocess.run(cmd, cwd=ws, capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, f'colcon build failed:\n{proc.stdout}\n{proc.stderr}'
    assert 'Finished <<< sdac_ros' in proc.stdout, proc.stdout
    return ws


def test_built_as_ament_python(colcon_install):
    """catkin_pkg read package.xml and colcon-ros chose the ament_python build type."""
    log = (colcon_install / 'log' / 'latest_build' / 'logger_all.log').read_text()
    assert "with type 'ros.ament_python' and name 'sdac_ros'" in log, log[-3000:]
    prefix = colcon_install / 'install' / 'sdac_ros'
    # the ament index marker: how ament_index_python (and so `ros2 run`) finds the package
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
            / 'sdac_ros').is_file()
    # only the ament_python build type writes the AMENT_PREFIX_PATH environment hook
    assert (prefix / 'share' / 'sdac_ros' / 'hook' / 'ament_prefix_path.dsv').is_file()


def _installed_env(ws: Path) -> dict[str, str]:
    prefix = ws / 'install' / 'sdac_ros'
    site = next(prefix.glob('lib/python3*/site-packages'))
    env = dict(os.environ)
    env['AMENT_PREFIX_PATH'] = str(prefix)
    env['PYTHONPATH'] = os.pathsep.join([str(site), env.get('PYTHONPATH', '')]).rstrip(os.pathsep)
    env.pop('SDAC_ROS_SHARE', None)
    return env


def test_ament_index_finds_every_executable(colcon_install):
    """What `ros2 run sdac_ros <exe>` does: prefix from the ament index, then lib/sdac_ros."""
    script = (
        'import os, sys\n'
        'from ament_index_python.packages import get_package_prefix, '
        'get_package_share_directory\n'
        "prefix = get_package_prefix('sdac_ros')\n"
        "print(prefix); print(get_package_share_directory('sdac_ros'))\n"
    )
    proc = subprocess.run([sys.executable, '-c', script], env=_installed_env(colcon_install),
                          capture_output=True, text=True, timeout=60, cwd=colcon_install)
    assert proc.returncode == 0, proc.stderr
    prefix, share = (Path(p) for p in proc.stdout.split())
    assert prefix == colcon_install / 'install' / 'sdac_ros'
    for exe in EXECUTABLES:
        path = prefix / 'lib' / 'sdac_ros' / exe
        assert path.is_file(), f'{exe} missing from {path.parent}'
        assert os.access(path, os.X_OK), f'{path} is not executable'
    assert share == prefix / 'share' / 'sdac_ros'
    for item in ('config', 'launch'):
        assert (share / item).is_dir(), f'share/sdac_ros/{item} is not installed'
    assert (share / 'package.xml').is_file()
    for sub in ('config', 'launch'):  # every data file of the checkout is installed
        for src in (ROOT / sub).rglob('*'):
            if src.is_file() and '__pycache__' not in src.parts:
                assert (share / src.relative_to(ROOT)).is_file(), f'{src} not installed'


def test_installed_code_runs_from_the_install(colcon_install):
    """The installed `analyze` runs and imports the installed copy, and the data folder
    resolves to share/sdac_ros of the install (not to the source checkout)."""
    env = _installed_env(colcon_install)
    prefix = colcon_install / 'install' / 'sdac_ros'
    proc = subprocess.run([str(prefix / 'lib' / 'sdac_ros' / 'analyze'), '--help'], env=env,
                          capture_output=True, text=True, timeout=120, cwd=colcon_install)
    assert proc.returncode == 0, proc.stderr
    assert 'usage' in proc.stdout.lower()
    proc = subprocess.run([sys.executable, '-c', 'import sdac_ros; print(sdac_ros.__file__)'],
                          env=env, capture_output=True, text=True, timeout=60, cwd=colcon_install)
    assert proc.returncode == 0, proc.stderr
    assert Path(proc.stdout.strip()).is_relative_to(prefix), proc.stdout
    if not any((ROOT / 'config' / 'robots').glob('*.yaml')):
        pytest.skip('no robot configs in the checkout yet')
    script = 'import sim_bridge.paths as p; print(p.share_dir())'
    proc = subprocess.run([sys.executable, '-c', script], env=env, capture_output=True,
                          text=True, timeout=60, cwd=colcon_install)
    assert proc.returncode == 0, proc.stderr
    assert Path(proc.stdout.strip()) == prefix / 'share' / 'sdac_ros'

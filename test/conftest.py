# Copyright 2026 spindle_sim_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Test-suite setup shared by every test module.

At import, before any test module can import rclpy, this pins the ROS 2
network to the machine: ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (DDS
discovery stays on loopback) and a per-run ``ROS_DOMAIN_ID`` (kept when the
caller, e.g. ``scripts/test``, already chose one; otherwise derived from the
process id), so concurrent runs do not see each other. It also puts the
repository root on ``sys.path``, so ``import spindle_sim_ros`` finds the
source tree.

Fixtures
--------
colcon_install
    Builds the package the ROS way (``colcon build``) once per session into
    a temporary directory and returns the install base.

Running an installed executable
-------------------------------
Without a ROS installation, sourcing ``<install>/setup.bash`` (or
``local_setup.sh``) works, since colcon generates it, and sets
``PYTHONPATH``, ``AMENT_PREFIX_PATH`` and ``COLCON_PREFIX_PATH``.
:func:`installed_env` builds the same environment without a shell::

    def test_something(colcon_install):
        exe = os.path.join(colcon_install, 'spindle_sim_ros', 'lib',
                           'spindle_sim_ros', 'sim')
        subprocess.run([exe], env=installed_env(colcon_install), ...)

The console scripts' shebang is the interpreter that ran colcon (this
suite's), so they find rclpy and numpy there; ``PYTHONPATH`` must hold
``<install>/spindle_sim_ros/lib/python3.X/site-packages`` for the package
and its entry-point metadata.
"""

import os
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGE = 'spindle_sim_ros'


def _pin_ros_network(environ):
    """Keep DDS on loopback and choose this run's domain id."""
    environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    environ.pop('ROS_STATIC_PEERS', None)
    if not environ.get('ROS_DOMAIN_ID'):
        environ['ROS_DOMAIN_ID'] = str(1 + os.getpid() % 100)


_pin_ros_network(os.environ)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)


def site_packages(install_dir):
    """
    Return the installed package's ``site-packages`` directory.

    Parameters
    ----------
    install_dir : str
        colcon install base (the directory holding ``setup.bash``).

    Returns
    -------
    str
        ``<install_dir>/spindle_sim_ros/lib/python3.X/site-packages``.

    """
    version = f'python{sys.version_info.major}.{sys.version_info.minor}'
    return os.path.join(install_dir, PACKAGE, 'lib', version,
                        'site-packages')


def installed_env(install_dir, base=None):
    """
    Return the environment ``source <install_dir>/setup.bash`` would give.

    Parameters
    ----------
    install_dir : str
        colcon install base.
    base : dict, optional
        Environment to extend (default: a copy of ``os.environ``, which
        already has the loopback/domain settings of this module).

    Returns
    -------
    dict
        ``base`` with ``PYTHONPATH``, ``AMENT_PREFIX_PATH`` and
        ``COLCON_PREFIX_PATH`` prefixed by the install, and the ROS network
        pinned to loopback.

    """
    env = dict(os.environ if base is None else base)

    def prepend(name, value):
        old = env.get(name)
        env[name] = value + (os.pathsep + old if old else '')

    prepend('PYTHONPATH', site_packages(install_dir))
    prepend('AMENT_PREFIX_PATH', os.path.join(install_dir, PACKAGE))
    prepend('COLCON_PREFIX_PATH', install_dir)
    _pin_ros_network(env)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def _colcon_command():
    """Return the command that runs colcon with this interpreter."""
    script = os.path.join(os.path.dirname(sys.executable), 'colcon')
    if not os.path.isfile(script):
        script = shutil.which('colcon')
    if script is None:
        pytest.skip('colcon is not installed (pip install '
                    'colcon-common-extensions)')
    # Run the script with this interpreter: colcon-python-setup-py builds
    # with the interpreter that runs colcon.
    return [sys.executable, script]


@pytest.fixture(scope='session')
def colcon_install(tmp_path_factory):
    """
    Build the package with colcon into a temporary directory.

    Runs ``colcon build --packages-select spindle_sim_ros`` with build, install
    and log bases in a pytest temporary directory, so the source tree stays
    clean.

    Returns
    -------
    str
        The install base; see :func:`installed_env` for running what it
        holds.

    """
    base = tmp_path_factory.mktemp('colcon')
    install = base / 'install'
    cmd = _colcon_command() + [
        '--log-base', str(base / 'log'),
        'build',
        '--base-paths', ROOT,
        '--build-base', str(base / 'build'),
        '--install-base', str(install),
        '--packages-select', PACKAGE,
        '--event-handlers', 'console_direct-', 'console_cohesion+',
    ]
    result = subprocess.run(cmd, cwd=str(base), capture_output=True,
                            text=True, timeout=600)
    if result.returncode != 0:
        pytest.fail('colcon build failed:\n' + result.stdout[-4000:]
                    + result.stderr[-4000:])
    return str(install)

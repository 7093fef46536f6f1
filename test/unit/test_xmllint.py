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
``package.xml`` is well-formed and a valid format-3 package manifest.

This substitutes for ``ament_xmllint``. There is no ROS 2 Jazzy wheel of it
(``ros-jazzy-ament-xmllint``: no matching distribution); PyPI has an older
``ament-xmllint`` 0.14.2, but it shells out to the ``xmllint`` program and
hands it the schema URL from the ``<?xml-model?>`` line, so xmllint would
download ``package_format3.xsd`` from the ROS server: network traffic off
the machine, which this suite never makes. Instead: the XML is parsed with
the standard library (well-formedness), the ``xml-model`` line and the root
element are checked for format 3, and ``catkin_pkg`` (installed with colcon)
parses and validates the manifest, which is what colcon and rosdep read.
"""

import os
import xml.dom.minidom

from catkin_pkg.package import parse_package
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
MANIFEST = os.path.join(ROOT, 'package.xml')

EXEC_DEPENDS = {'rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs',
                'diagnostic_msgs', 'rosgraph_msgs', 'std_srvs',
                'python3-numpy', 'python3-scipy', 'python3-yaml',
                'launch', 'launch_ros'}
TEST_DEPENDS = {'ament_copyright', 'ament_flake8', 'ament_pep257',
                'ament_xmllint', 'python3-pytest'}


@pytest.mark.linter
@pytest.mark.xmllint
def test_package_xml_is_well_formed_format_3():
    doc = xml.dom.minidom.parse(MANIFEST)
    root = doc.documentElement
    assert root.tagName == 'package'
    assert root.getAttribute('format') == '3'
    models = [node for node in doc.childNodes
              if node.nodeType == node.PROCESSING_INSTRUCTION_NODE
              and node.target == 'xml-model']
    assert models and 'package_format3.xsd' in models[0].data


@pytest.mark.linter
@pytest.mark.xmllint
def test_package_xml_is_a_valid_manifest():
    package = parse_package(MANIFEST)
    package.validate()
    assert package.package_format == 3
    assert package.name == 'spindle_sim_ros'
    assert package.version == '0.1.0'
    assert package.licenses == ['Apache-2.0']
    assert package.get_build_type() == 'ament_python'
    assert EXEC_DEPENDS <= {d.name for d in package.exec_depends}
    assert TEST_DEPENDS <= {d.name for d in package.test_depends}


def test_setup_py_version_matches_package_xml():
    with open(os.path.join(ROOT, 'setup.py'), encoding='utf-8') as f:
        text = f.read()
    assert f"version='{parse_package(MANIFEST).version}'" in text

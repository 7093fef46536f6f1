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
Read and write the ROS parameter file (``config/spindle.yaml``).

The file is a ROS 2 parameter file: ``/**: ros__parameters:`` (or a node
name instead of ``/**``) holding nested mappings, ``motor: {poles: 4}``, or
dotted keys, ``motor.poles: 4``. The same file is read by the node (through
rclpy's ``--params-file``) and by the command-line tools (here).
"""

from typing import Any, Dict, Iterable, Optional

import yaml

from .params import all_fields, iter_fields, ParameterError, \
    parse_assignments, SpindleConfig, with_values


def _flatten(prefix: str, node: Any, out: Dict[str, Any]) -> None:
    if isinstance(node, dict):
        for key, value in node.items():
            _flatten(f'{prefix}.{key}' if prefix else str(key), value, out)
    else:
        out[prefix] = node


def read_parameter_file(path: str, node_name: str = 'spindle_sim'
                        ) -> Dict[str, Any]:
    """
    Return ``{'name': value}`` of a ROS 2 parameter file.

    Parameters
    ----------
    path : str
        YAML file with ``<node or /**>: ros__parameters: ...``.
    node_name : str
        Sections for ``/**``, ``node_name`` and ``/node_name`` are merged
        in that order.

    Raises
    ------
    ParameterError
        When the file cannot be read or has no ``ros__parameters``.

    """
    try:
        with open(path, encoding='utf-8') as f:
            doc = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ParameterError('--params', path, f'cannot read: {first}'
                             ) from None
    if not isinstance(doc, dict):
        raise ParameterError('--params', path, 'not a ROS parameter file')
    out: Dict[str, Any] = {}
    found = False
    for key in ('/**', node_name, '/' + node_name):
        section = doc.get(key)
        if isinstance(section, dict) and 'ros__parameters' in section:
            found = True
            _flatten('', section['ros__parameters'] or {}, out)
    if not found:
        raise ParameterError('--params', path, "no '/**: ros__parameters:' "
                             f"or '{node_name}: ros__parameters:' section")
    return out


def load_config(params_file: Optional[str] = None,
                assignments: Iterable[str] = (),
                extra_names: Iterable[str] = ()) -> SpindleConfig:
    """
    Build a :class:`SpindleConfig` from a parameter file and overrides.

    Parameters
    ----------
    params_file : str, optional
        ROS parameter file; None for the built-in defaults.
    assignments : iterable of str
        ``'component.field=value'`` overrides, applied after the file.
    extra_names : iterable of str
        Names that are not model parameters but are allowed in the file
        (the node's own parameters); they are ignored here.

    Raises
    ------
    ParameterError
        One line naming the first bad parameter.

    """
    values: Dict[str, Any] = {}
    if params_file:
        values.update(read_parameter_file(params_file))
    values.update(parse_assignments(assignments))
    known = all_fields()
    allowed_extra = set(extra_names)
    model_values = {}
    for name, value in values.items():
        if name in known:
            model_values[name] = value
        elif name not in allowed_extra:
            raise ParameterError(name, value, 'unknown parameter')
    return with_values(SpindleConfig(), model_values)


def dump_parameter_file(config: SpindleConfig,
                        extra: Optional[Dict[str, Any]] = None) -> str:
    """Return the text of a parameter file holding every value of config."""
    lines = ['# spindle_sim_ros parameters: every model parameter with its',
             '# default. Units and ranges: README.md, or the parameter',
             '# descriptors (ros2 param describe /spindle_sim <name>).',
             '/**:', '  ros__parameters:']
    for name, value in (extra or {}).items():
        lines.append(f'    {name}: {_yaml_value(value)}')
    current = None
    for name, value, info in iter_fields(config):
        comp, fname = name.split('.', 1)
        if comp != current:
            lines.append(f'    {comp}:')
            current = comp
        unit = f' [{info.units}]' if info.units else ''
        lines.append(f'      {fname}: {_yaml_value(value)}  #{unit} '
                     f'{info.range_text()}'.rstrip())
    return '\n'.join(lines) + '\n'


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        text = repr(value)
        return text if ('.' in text or 'e' in text or 'n' in text) \
            else text + '.0'
    if isinstance(value, str):
        return f"'{value}'"
    return str(value)

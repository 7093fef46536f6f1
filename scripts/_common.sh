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

# Sourced by scripts/run and scripts/test: makes sure .venv exists and holds
# requirements-dev.txt, then sets the environment every run needs.
#
#   SPINDLE_ROOT      repository root
#   SPINDLE_PYTHON    the venv's interpreter
#
# The venv is (re)installed only when the requirements files (or the
# interpreter) changed since the last install: a stamp file in .venv holds
# their hash.

SPINDLE_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$SPINDLE_ROOT/.venv"

_spindle_base_python() {
    local candidate
    for candidate in python3.11 python3; do
        if command -v "$candidate" >/dev/null 2>&1 &&
           "$candidate" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
               >/dev/null 2>&1; then
            command -v "$candidate"
            return 0
        fi
    done
    echo "error: need Python 3.11 or newer (python3.11 or python3)" >&2
    return 1
}

_spindle_requirements_hash() {
    cat "$SPINDLE_ROOT/requirements.txt" "$SPINDLE_ROOT/requirements-dev.txt" \
        | sha256sum | cut -d' ' -f1
}

_spindle_ensure_venv() {
    mkdir -p "$VENV"
    # Serialise concurrent first runs on the same clone.
    exec 9>"$VENV/.lock"
    if command -v flock >/dev/null 2>&1; then
        flock 9
    fi
    if [ ! -x "$VENV/bin/python" ]; then
        local base
        base="$(_spindle_base_python)"
        echo "scripts: creating $VENV with $base" >&2
        "$base" -m venv "$VENV"
    fi
    local want have=""
    want="$(_spindle_requirements_hash)-$("$VENV/bin/python" -c \
        'import sys; print("%d.%d.%d" % sys.version_info[:3])')"
    [ -f "$VENV/.requirements.stamp" ] && have="$(cat "$VENV/.requirements.stamp")"
    if [ "$want" != "$have" ]; then
        echo "scripts: installing requirements-dev.txt into .venv" \
             "(first run or requirements changed)" >&2
        local start=$SECONDS
        "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
            -r "$SPINDLE_ROOT/requirements-dev.txt"
        echo "$want" > "$VENV/.requirements.stamp"
        echo "scripts: .venv ready in $((SECONDS - start)) s" >&2
    fi
    exec 9>&-
}

_spindle_ensure_venv

SPINDLE_PYTHON="$VENV/bin/python"
export VIRTUAL_ENV="$VENV"
export PATH="$VENV/bin:$PATH"
export PYTHONPATH="$SPINDLE_ROOT${PYTHONPATH:+:$PYTHONPATH}"

# ROS 2 network rule: discovery on loopback only. The domain id is each
# script's choice: scripts/run keeps the user's (default 0, ROS's own, so a
# second terminal sees the node), scripts/test a private one
# (_spindle_private_domain).
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_STATIC_PEERS

# Export a per-run domain id (1..100, from the process id) unless the
# caller chose one other than 0: domain 0 is where a user's nodes run
# (scripts/run's default), and tests must not see them.
_spindle_private_domain() {
    if [ -z "${ROS_DOMAIN_ID:-}" ] || [ "${ROS_DOMAIN_ID}" = 0 ]; then
        export ROS_DOMAIN_ID="$((1 + $$ % 100))"
    fi
}

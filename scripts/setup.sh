# Sourced by the other scripts with the extras they need (`source setup.sh plot dev`): makes
# ./.venv and installs mavboat with those extras into it. Installs only when pyproject.toml
# changed since the last install or an extra is asked for that is not there yet; an install
# under an unchanged pyproject.toml keeps the extras installed before.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
python="${PYTHON:-python3}"
if ! "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    echo "mavboat needs Python 3.11 or newer as '$python' (set PYTHON=...)" >&2
    exit 2
fi
venv="$root/.venv"
if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
stamp="$venv/.mavboat-installed"  # one line: the hash of pyproject.toml, then the extras installed
hash="$(sha256sum "$root/pyproject.toml" | cut -d' ' -f1)"
extras=""  # the extras installed under this pyproject.toml, each with a space either side; "" when none is
if [ -f "$stamp" ] && read -r stamp_hash stamp_extras < "$stamp" && [ "$stamp_hash" = "$hash" ]; then
    extras=" ${stamp_extras} "
fi
install=false
[ -n "$extras" ] || { install=true; extras=" "; }
for extra in "$@"; do
    case "$extras" in
        *" $extra "*) ;;
        *) extras="$extras$extra "; install=true ;;
    esac
done
if "$install"; then
    wanted="$(echo $extras)"  # "plot dev"
    spec="${wanted:+[${wanted// /,}]}"  # "[plot,dev]"
    echo "setting up $venv: installing mavboat$spec ..." >&2
    "$venv/bin/python" -m pip install --quiet --upgrade pip >&2
    "$venv/bin/python" -m pip install --quiet -e "$root$spec" >&2
    echo "$hash $wanted" > "$stamp"
fi

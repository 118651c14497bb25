# Sourced by the CI checks that install the package from outside the repository: sets
# `repo` (this checkout), `python` (the interpreter given as $1, default python) and `work`
# (a temporary folder removed on exit) holding `src`, a copy of the checkout without .git,
# build/ and runs/ (so setuptools' build/ and *.egg-info stay out of the checkout).
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
python="${1:-python}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir "$work/src"
tar -C "$repo" --exclude=./.git --exclude=./build --exclude=./runs -cf - . | tar -C "$work/src" -xf -

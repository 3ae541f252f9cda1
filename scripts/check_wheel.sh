#!/usr/bin/env bash
# physlearn from a wheel, outside any checkout: build a wheel from the checkout's files, install it in a fresh
# virtual environment, and from an empty temporary directory run `physlearn fidelity`, `physlearn run` and pytest on
# a copy of tests/ (which then imports the installed package: tests/under_test.py). The tests of the checkout's own
# files (pyproject.toml, cluster/, the source a wheel is built from) read them from the copy of the source the wheel
# was built from ($root/src, named by PHYSLEARN_CHECKOUT), so nothing skips for want of a checkout.
#
#   scripts/check_wheel.sh                                   # everything at the real defaults (18 min here, 2 cores)
#   CHECK_WHEEL_RUN_SET="worlds=1 active.frames=600" CHECK_WHEEL_PYTEST="tests/world tests/envs" scripts/check_wheel.sh
#
# Environment (all optional):
#   PYTHON              interpreter the venv is made from (default: python3)
#   CHECK_WHEEL_DEPS    "index" (default): pip installs the wheel with its test extra and every dependency at
#                       pyproject.toml's bounds from the package index, torch from PyTorch's CPU index first;
#                       or a site-packages directory whose packages the venv sees through a .pth line (no
#                       download; the wheel itself is still the only physlearn)
#   CHECK_WHEEL_TORCH_INDEX  the index torch is installed from first, in index mode (default: PyTorch's CPU wheel
#                       index, https://download.pytorch.org/whl/cpu); empty: pip's own configuration (a machine
#                       whose pip finds the CPU wheel locally and cannot reach that index)
#   CHECK_WHEEL_RUN_SET space-separated KEY=VALUE overrides for `physlearn run` (default: none, the real defaults)
#   CHECK_WHEEL_PYTEST  pytest arguments, relative to the copy (default: "tests", the whole suite)
#   CHECK_WHEEL_DIR     work directory (default: a new mktemp -d); it is kept, with the run and the logs
# The last line is one JSON object: the wheel, the venv, and the exit status of each step.
set -euo pipefail

checkout="$(cd "$(dirname "$0")/.." && pwd)"
python="${PYTHON:-python3}"
deps="${CHECK_WHEEL_DEPS:-index}"
read -r -a run_set <<< "${CHECK_WHEEL_RUN_SET:-}"
read -r -a pytest_args <<< "${CHECK_WHEEL_PYTEST:-tests}"
root="${CHECK_WHEEL_DIR:-$(mktemp -d -t physlearn-wheel-XXXXXX)}"
mkdir -p "$root"
root="$(cd "$root" && pwd)"
case "$root/" in "$checkout"/*) echo "CHECK_WHEEL_DIR must be outside the checkout ($checkout)" >&2; exit 2 ;; esac
unset PYTHONPATH PYTHONHOME VIRTUAL_ENV
export PIP_DISABLE_PIP_VERSION_CHECK=1
step() { echo "== $* ($(date +%T))" >&2; }

step "source: the checkout's tracked and unignored files, copied to $root/src"
rm -rf "$root/src" "$root/dist"
mkdir -p "$root/src"
(cd "$checkout" && git ls-files -z --cached --others --exclude-standard | tar --null -T - -cf -) | tar -C "$root/src" -xf -

step "fresh venv $root/venv (dependencies: $deps)"
rm -rf "$root/venv"
if [ "$deps" = index ]; then
    "$python" -m venv "$root/venv"
    venv_python="$root/venv/bin/python"
    "$venv_python" -m pip install --quiet --upgrade pip
    step "wheel (pip's isolated build)"
    "$venv_python" -m pip wheel --quiet --no-deps -w "$root/dist" "$root/src"
    wheel="$(ls "$root"/dist/physlearn-*.whl)"
    # the wheel's own torch requirement (its bound picks no build; PyPI's Linux wheel is the CUDA one)
    torch_req="$("$venv_python" -c 'import sys, zipfile
z = zipfile.ZipFile(sys.argv[1]); meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
print(next(l.split(": ", 1)[1] for l in z.read(meta).decode().splitlines() if l.startswith("Requires-Dist: torch")))' "$wheel")"
    torch_index="${CHECK_WHEEL_TORCH_INDEX-https://download.pytorch.org/whl/cpu}"
    "$venv_python" -m pip install --quiet "$torch_req" ${torch_index:+--index-url "$torch_index"}
    "$venv_python" -m pip install --quiet "$wheel[test]"
else
    "$python" -m venv --without-pip "$root/venv"
    venv_python="$root/venv/bin/python"
    purelib="$("$venv_python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")"
    echo "$deps" > "$purelib/_check_wheel_deps.pth"
    step "wheel (no build isolation: setuptools from $deps)"
    "$venv_python" -m pip wheel --quiet --no-deps --no-build-isolation -w "$root/dist" "$root/src"
    wheel="$(ls "$root"/dist/physlearn-*.whl)"
    "$venv_python" -m pip install --quiet --no-deps --no-index "$wheel"
fi
export PATH="$root/venv/bin:$PATH"

work="$root/work"
rm -rf "$work"
mkdir -p "$work"
cd "$work"
step "the installed package, from $work"
"$venv_python" -c 'import pathlib, sys, physlearn
package = pathlib.Path(physlearn.__file__).resolve()
assert package.is_relative_to(pathlib.Path(sys.prefix).resolve()), f"physlearn comes from {package}, not the venv"
print("physlearn", physlearn.__version__, "from", package.parent)'

status_fidelity=0 status_run=0 status_pytest=0
step "physlearn fidelity"
physlearn fidelity > fidelity.log 2>&1 || status_fidelity=$?
tail -n 1 fidelity.log

step "physlearn run ${run_set[*]:-(the defaults)}"
set_args=()
for kv in "${run_set[@]}"; do set_args+=(--set "$kv"); done
physlearn run --no-progress "${set_args[@]}" > run.log 2>&1 || status_run=$?
tail -n 3 run.log
for f in report.md summary.json curves.jsonl; do
    [ -s "runs/main/$f" ] || { echo "missing runs/main/$f" >&2; [ "$status_run" != 0 ] || status_run=1; }
done

step "pytest ${pytest_args[*]} on a copy of tests/"
mkdir -p "$work/suite"
(cd "$checkout" && git ls-files -z --cached --others --exclude-standard tests | tar --null -T - -cf -) | tar -C "$work/suite" -xf -
cd "$work/suite"
PHYSLEARN_CHECKOUT="$root/src" "$venv_python" -m pytest -q -ra -p no:cacheprovider -o timeout=600 "${pytest_args[@]}" > "$work/pytest.log" 2>&1 \
    || status_pytest=$?
tail -n 40 "$work/pytest.log"

printf '{"wheel": "%s", "venv": "%s", "deps": "%s", "fidelity": %d, "run": %d, "pytest": %d}\n' \
    "$wheel" "$root/venv" "$deps" "$status_fidelity" "$status_run" "$status_pytest"
[ "$status_fidelity$status_run$status_pytest" = 000 ]

#!/usr/bin/env bash
# One-time, idempotent set-up: Debian packages (apt-get, only when missing), .venv on Debian's
# Python with system site packages, the project installed editable with numpy pinned to Debian's.
set -euo pipefail
cd "$(dirname "$0")/.."
PKGS="python3-dolfinx python3-petsc4py python3-slepc4py python3-mpi4py python3-gmsh python3-meshio python3-scipy \
python3-matplotlib python3-numba python3-venv python3-pip python3-dev python3-pytest python3-setuptools libopenblas0-pthread \
mpi-default-bin g++ make"
missing=()
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "setup: missing Debian packages: ${missing[*]}; install them as root (apt-get install ...)" >&2
    exit 1
  fi
  echo "setup: installing Debian packages: ${missing[*]}" >&2
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if [ ! -x .venv/bin/python ]; then
  /usr/bin/python3 -m venv --system-site-packages .venv
fi
# pip must never replace Debian's numpy/scipy (dolfinx is built against them)
/usr/bin/python3 -c 'import numpy, scipy; print(f"numpy=={numpy.__version__}\nscipy=={scipy.__version__}")' > .venv/constraints.txt
stamp=.venv/.installed-$(sha1sum pyproject.toml | cut -c1-12)
if [ ! -f "$stamp" ]; then
  .venv/bin/python -m pip install -q --no-build-isolation -c .venv/constraints.txt -e . >/dev/null
  .venv/bin/python -m pip install -q -c .venv/constraints.txt ruff >/dev/null 2>&1 || echo "setup: ruff not installed (optional)" >&2
  .venv/bin/python -m pip install -q -c .venv/constraints.txt exudyn >/dev/null 2>&1 || echo "setup: exudyn not installed (optional peer)" >&2
  rm -f .venv/.installed-*; touch "$stamp"
fi
.venv/bin/python -c 'import numpy, sys; sys.exit(0 if numpy.__file__.startswith("/usr/") else "setup: numpy is not Debian'"'"'s")'

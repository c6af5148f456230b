#!/usr/bin/env bash
# The single list of what platoon needs: Debian 12 packages only.
# Does nothing when everything is already installed.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libboost-graph-dev       # the road tree
  nlohmann-json3-dev       # instance, solution and config files
  libcli11-dev             # the command line
  libgtest-dev libgmock-dev googletest  # tests
  libbenchmark-dev         # bench/
  coinor-libcbc-dev        # MILP engine of the exact solvers
  coinor-libipopt-dev      # Ipopt: the logit solver's engine ipopt
  libsuitesparse-dev       # UMFPACK: the Markov chains of the dynamics
  libopenmpi-dev openmpi-bin  # studies over MPI ranks (mpirun)
  libnlopt-cxx-dev         # NLopt: the worst-case instance search's global algorithms
  clang libclang-rt-14-dev clang-tidy  # fuzzing (libFuzzer) and static analysis in CI
  liblapack-dev libopenblas0-serial  # dense LU of the logit path's slot blocks; OpenBLAS (one thread) as the BLAS of UMFPACK and LAPACK
  python3 python3-matplotlib  # plots of the study
  pybind11-dev python3-dev python3-numpy  # the Python module (python/)
  python3-pytest python3-pandas  # its tests, and StudyResult.dataframe()
  python3-scipy            # the tests' independent recomputation of a study's summary (Student t quantiles)
  jupyter-nbconvert python3-ipykernel python3-nbformat python3-nbclient  # the tutorials, executed by the tests
  mkdocs                   # the manual (make docs)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

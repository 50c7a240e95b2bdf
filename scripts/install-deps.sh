#!/usr/bin/env bash
# Installs the Debian 12 packages omnidp needs, only those that are missing.
# Runs `apt-get update` only when something must be installed. Safe to run again.
#   install-deps.sh          what building and running omnidp needs (make build, make demo)
#   install-deps.sh --test   also what only the tests need (make test): Debian's chromium for the
#                            browser tests, clang with its sanitizer runtimes and libFuzzer,
#                            libfaketime for the wall-clock step test, and the pinned npm test
#                            tools in tests/web (iwer, Meta's WebXR emulation runtime: no Debian
#                            package emulates a headset)
set -euo pipefail
cd "$(dirname "$0")/.."
test_deps=0
[ "${1:-}" = "--test" ] && test_deps=1

packages=(
  build-essential cmake pkg-config git
  libhdf5-dev hdf5-tools        # episode files (serial HDF5), h5dump for tests
  libzstd-dev                   # Zstandard filter 32015
  libcli11-dev                  # omnidp command line
  nlohmann-json3-dev            # --json output, XR messages
  zlib1g-dev                    # PNG previews
  libfreetype-dev fonts-dejavu-core  # the previews' labels (FreeType, DejaVu Sans)
  libssl-dev                    # WebXR server (TLS, self-signed certificate)
  fastddsgen libfastrtps-dev     # G1 DDS link (types generated at build time)
  cyclonedds-dev cyclonedds-tools  # independent DDS peer for the interop tests
  libeigen3-dev liburdfdom-dev coinor-libipopt-dev  # robot model, kinematics, arm IK
  libmujoco-dev                 # simulator
  libgtest-dev libgmock-dev libbenchmark-dev
  libblosc-dev                  # DP3 / iDP3 zarr export (Blosc chunks)
  python3-h5py python3-numpy python3-zarr  # independent readers used by the tests (/usr/bin/python3)
  python3-torch                 # the PyTorch reference of the policy (tests, training script)
)
if [ $test_deps = 1 ]; then
  packages+=(
    chromium                    # headless browser for the WebXR page tests (driven over DevTools)
    nodejs npm                  # runs the page test driver and installs its pinned npm tools
    node-ws                     # the driver's DevTools WebSocket client
    clang libclang-rt-14-dev    # sanitizer builds (make test-asan, test-tsan): ASan, UBSan, TSan, LSan
    libfuzzer-14-dev            # the fuzz_<parser> targets (make fuzz)
    libfaketime                 # steps the wall clock of one process (apps.record_clock), not the machine's
    clang-format                # make format-check (CI fails on a file .clang-format would change)
    python3-yaml                # converters.export reads the shipped trainer configs (also a python3-torch dependency)
  )
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# node and npm may come from elsewhere than Debian (then they are not dpkg packages).
if [ $test_deps = 1 ]; then
  kept=()
  for p in "${missing[@]}"; do
    case $p in nodejs) command -v node >/dev/null || kept+=("$p") ;; npm) command -v npm >/dev/null || kept+=("$p") ;; *) kept+=("$p") ;; esac
  done
  missing=("${kept[@]}")
fi

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The browser tests' npm tools, exactly as tests/web/package-lock.json pins them.
if [ $test_deps = 1 ]; then
  want=$(node -p 'require("./tests/web/package-lock.json").packages["node_modules/iwer"].version')
  have=$(node -p 'require("./tests/web/node_modules/iwer/package.json").version' 2>/dev/null || true)
  if [ "$want" != "$have" ]; then
    echo "install-deps: npm ci in tests/web (iwer $want)"
    (cd tests/web && npm ci --no-audit --no-fund --loglevel=error)
  fi
fi

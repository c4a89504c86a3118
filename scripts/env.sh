# Sourced by the scripts in this folder: the one setting for every path (README, "Data") and the thread count.
#   PCL_MCHMM_DATA_DIR   data folder (default ../shared/data beside the repository)
#   PCL_MCHMM_BUILD_DIR  build directory (default ./build)
#   THREADS              OpenMP threads (default: nproc)
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PCL_MCHMM_DATA_DIR="${PCL_MCHMM_DATA_DIR:-$ROOT/../shared/data}"
BUILD_DIR="${PCL_MCHMM_BUILD_DIR:-$ROOT/build}"
THREADS="${THREADS:-$(nproc)}"

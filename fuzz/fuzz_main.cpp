// libFuzzer driver: compiled once per target with -DPCL_MCHMM_FUZZ_TARGET=<function>.
#include "fuzz_targets.h"

#include <cstddef>
#include <cstdint>

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  pcl_mchmm::fuzz::PCL_MCHMM_FUZZ_TARGET (
      std::string (reinterpret_cast<const char*> (data), size));
  return 0;
}

#pragma once

/** \file stopwatch.h
 * \brief Wall-clock seconds for the evaluation harness and the apps' reports. */

#include <chrono>

namespace pcl_mchmm {
namespace evaluation {

/** \brief Seconds since construction (steady clock). */
class Stopwatch {
public:
  Stopwatch() : start_ (std::chrono::steady_clock::now()) {}
  double
  seconds () const
  {
    return std::chrono::duration<double> (std::chrono::steady_clock::now() - start_)
        .count();
  }

private:
  std::chrono::steady_clock::time_point start_;
};

} // namespace evaluation
} // namespace pcl_mchmm

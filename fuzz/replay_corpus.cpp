// Replays a fuzz corpus through the fuzz entry points, with the normal compiler (no
// libFuzzer): `replay_corpus DIR...`, where each DIR is named after its target
// (fuzz/regression/ply, fuzz/corpus/off, ...). A crash, a sanitizer report or a broken
// contract aborts the process, which fails the CTest test; otherwise it prints how
// many files each target read and exits 0.
#include "fuzz_targets.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

int
main (int argc, char** argv)
{
  namespace fs = std::filesystem;
  if (argc < 2) {
    std::cerr << "usage: replay_corpus DIR... (each DIR named after its target)\n";
    return 2;
  }
  for (int a = 1; a < argc; ++a) {
    const fs::path dir (argv[a]);
    const auto target = pcl_mchmm::fuzz::targetByName (dir.filename().string());
    std::error_code ec;
    if (target == nullptr || !fs::is_directory (dir, ec)) {
      std::cerr << "error: " << dir << " is not a corpus folder named after a target\n";
      return 2;
    }
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator (dir))
      if (e.is_regular_file())
        files.push_back (e.path());
    std::sort (files.begin(), files.end());
    for (const auto& f : files) {
      std::ifstream in (f, std::ios::binary);
      std::ostringstream bytes;
      bytes << in.rdbuf();
      std::cerr << "  " << f.string() << "\n";
      target (bytes.str());
    }
    std::cout << dir.string() << ": " << files.size() << " inputs, no crash\n";
  }
  return 0;
}

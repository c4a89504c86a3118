#pragma once

/** \file fuzz_targets.h
 * \brief The entry points of the fuzz campaign (issue #21), one per parser of untrusted
 * input. libFuzzer drivers (fuzz_<target>.cpp) and the CTest replay of the regression
 * corpus (replay_corpus.cpp, built with the normal compiler) call the same functions.
 *
 * Each feeds one input through the library's public reader, then checks the reader's
 * contract and aborts when it breaks (to the fuzzer, a crash): a failed read leaves its
 * output empty with a message; a successful one gives finite, in-range values.
 */

#include <string>

namespace pcl_mchmm {
namespace fuzz {

using Target = void (*) (const std::string& bytes);

void
fuzzOFF (const std::string& bytes); ///< mesh::parseOFF, then TriangleMesh::build
void
fuzzPLY (const std::string& bytes); ///< io::loadPolygonMesh (.ply) + typed PLY load
void
fuzzPCD (const std::string& bytes); ///< io::loadPolygonMesh (.pcd) + keypoint PCD load
void
fuzzOBJ (const std::string& bytes); ///< io::loadPolygonMesh (.obj)
void
fuzzConf (const std::string& bytes); ///< mesh::parseStanfordConf
void
fuzzSignaturePCD (const std::string& bytes); ///< signature cache: PCD + fromSignature
void
fuzzSceneJSON (const std::string& bytes); ///< recognition::parseSceneTruth

/// The target of that name ("off", "ply", "pcd", "obj", "conf", "signature",
/// "scene_json");
/// nullptr for another.
Target
targetByName (const std::string& name);

} // namespace fuzz
} // namespace pcl_mchmm

#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace recognition {

/** \brief One ground-truth instance of a generated scene (`scene_NNN.json`). */
struct SceneTruthInstance {
  std::string name;         ///< library model name
  double occlusion = 0;     ///< fraction of the model's surface hidden, in [0, 1]
  double bbox_diagonal = 0; ///< of the scaled model, > 0 (scales the position gate)
  Eigen::Matrix4d model_to_scene = Eigen::Matrix4d::Identity(); ///< rigid
};

/** \brief The ground truth of one scene as written by mchmm_make_scenes. */
struct SceneTruth {
  std::string mesh; ///< the scene mesh, relative to the JSON's folder
  std::vector<SceneTruthInstance> models;
};

/** \brief Parses and validates a scene JSON: `mesh` a non-empty string; `models` an
 * array of objects, each with a non-empty `name`, `occlusion` in [0, 1],
 * `bbox_diagonal` finite and > 0, and `model_to_scene` 16 finite numbers (row major)
 * forming a rigid transform (isRigid). Nothing invalid is scored: an occlusion of 1.5
 * or a non-rigid pose is an error, as is a missing field or a wrong type (which would
 * otherwise be a nlohmann exception). \return false with "<name>: <what>" in `error`;
 * `truth` is then empty. */
bool
parseSceneTruth (const std::string& json_text,
                 SceneTruth& truth,
                 std::string* error = nullptr,
                 const std::string& source_name = "<memory>");

/** \brief parseSceneTruth on the contents of `path` (noted as an input file, so no
 * output of the run may replace it). */
bool
readSceneTruth (const std::string& path,
                SceneTruth& truth,
                std::string* error = nullptr);

} // namespace recognition
} // namespace pcl_mchmm

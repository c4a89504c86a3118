#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/common/file_checks.h>
#include <pcl_mchmm/recognition/scene_generator.h>
#include <pcl_mchmm/recognition/scene_truth.h>

#include <nlohmann/json.hpp>

#include <cmath>

namespace pcl_mchmm {
namespace recognition {

namespace {

bool
finiteNumber (const nlohmann::json& j, double& value)
{
  if (!j.is_number())
    return false;
  value = j.get<double>();
  return std::isfinite (value);
}

/// Checks one instance; the empty string when it is valid, else what is wrong.
std::string
parseInstance (const nlohmann::json& j, SceneTruthInstance& out)
{
  if (!j.is_object())
    return "is not an object";
  const auto name = j.find ("name");
  if (name == j.end() || !name->is_string() || name->get<std::string>().empty())
    return "has no 'name' string";
  out.name = name->get<std::string>();
  const auto occlusion = j.find ("occlusion");
  if (occlusion == j.end() || !finiteNumber (*occlusion, out.occlusion) ||
      out.occlusion < 0.0 || out.occlusion > 1.0)
    return "needs an 'occlusion' in [0, 1]";
  const auto diagonal = j.find ("bbox_diagonal");
  if (diagonal == j.end() || !finiteNumber (*diagonal, out.bbox_diagonal) ||
      !(out.bbox_diagonal > 0.0))
    return "needs a finite 'bbox_diagonal' > 0";
  const auto pose = j.find ("model_to_scene");
  if (pose == j.end() || !pose->is_array() || pose->size() != 16)
    return "needs 'model_to_scene' as 16 numbers (row-major 4 x 4)";
  for (int k = 0; k < 16; ++k)
    if (!finiteNumber ((*pose)[k], out.model_to_scene (k / 4, k % 4)))
      return "has a non-numeric or non-finite 'model_to_scene' entry";
  if (!isRigid (out.model_to_scene))
    return "has a 'model_to_scene' that is not a rigid transform";
  return "";
}

} // namespace

bool
parseSceneTruth (const std::string& json_text,
                 SceneTruth& truth,
                 std::string* error,
                 const std::string& source_name)
{
  truth = SceneTruth();
  const auto fail = [&] (const std::string& why) {
    truth = SceneTruth();
    if (error != nullptr)
      *error = source_name + ": " + why;
    return false;
  };
  // No exceptions: a parse error is a discarded value.
  const nlohmann::json j = nlohmann::json::parse (json_text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    return fail ("not a JSON object");
  const auto mesh = j.find ("mesh");
  if (mesh == j.end() || !mesh->is_string() || mesh->get<std::string>().empty())
    return fail ("no 'mesh' string");
  truth.mesh = mesh->get<std::string>();
  const auto models = j.find ("models");
  if (models == j.end() || !models->is_array())
    return fail ("no 'models' array");
  for (std::size_t i = 0; i < models->size(); ++i) {
    SceneTruthInstance inst;
    const std::string why = parseInstance ((*models)[i], inst);
    if (!why.empty())
      return fail ("models[" + std::to_string (i) + "] " + why);
    truth.models.push_back (inst);
  }
  return true;
}

bool
readSceneTruth (const std::string& path, SceneTruth& truth, std::string* error)
{
  truth = SceneTruth();
  noteInputFile (path);
  std::string text;
  return readWholeFile (path, text, error) &&
         parseSceneTruth (text, truth, error, path);
}

} // namespace recognition
} // namespace pcl_mchmm

// Every app's command line: --help exits 0 and states the defaults the code uses, an
// unknown flag, a stray argument or a bad number exits 2 with a message, and the mesh
// may stand anywhere. The apps are run as a user runs them (their paths come from
// CMake).
#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/recognition/recognition_by_fitting.h>
#include <pcl_mchmm/recognition/scene_generator.h>

#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <gtest/gtest.h>

#include "app_common.h"
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <thread>

using namespace pcl_mchmm;

namespace {

/// A scratch path of this process: two test runs at once (the Release and the
/// sanitizer suite, or ctest -j) must not remove each other's files.
std::filesystem::path
scratchPath (const std::string& name, const std::string& extension = "")
{
  return std::filesystem::temp_directory_path() /
         (name + "_" + std::to_string (::getpid()) + extension);
}

struct AppRun {
  int status = -1;
  std::string output; ///< stdout and stderr
};

AppRun
runApp (const std::string& app, const std::string& args)
{
  AppRun r;
  const std::string command =
      std::string (PCL_MCHMM_APP_DIR) + "/" + app + " " + args + " 2>&1";
  FILE* pipe = popen (command.c_str(), "r");
  if (pipe == nullptr)
    return r;
  char buffer[4096];
  while (std::fgets (buffer, sizeof (buffer), pipe) != nullptr)
    r.output += buffer;
  const int status = pclose (pipe);
  r.status = WIFEXITED (status) ? WEXITSTATUS (status) : -1;
  return r;
}

/// The defaults --help states: "--name VALUE_NAME (=default)" -> {name: default}.
std::map<std::string, std::string>
helpDefaults (const std::string& help)
{
  std::map<std::string, std::string> out;
  const std::regex option (R"(--([a-z0-9-]+) [^ ]+ \(=([^)]*)\))");
  for (std::sregex_iterator it (help.begin(), help.end(), option), end; it != end; ++it)
    out[(*it)[1]] = (*it)[2];
  return out;
}

const std::vector<std::string> kApps = {"mchmm_describe",
                                        "mchmm_eval_tosca",
                                        "mchmm_register",
                                        "mchmm_make_scenes",
                                        "mchmm_make_multiview",
                                        "mchmm_recognize",
                                        "mchmm_eval_recognition",
                                        "mchmm_match"};

} // namespace

TEST (AppCommandLine, HelpExitsZeroAndStatesTheThreadsDefault)
{
  for (const auto& app : kApps) {
    const AppRun r = runApp (app, "--help");
    EXPECT_EQ (r.status, 0) << app << "\n" << r.output;
    EXPECT_NE (r.output.find ("Usage: " + app), std::string::npos) << app;
    if (app != "mchmm_make_scenes" &&
        app != "mchmm_make_multiview") { // the scene generators are single-threaded
      EXPECT_EQ (helpDefaults (r.output)["threads"], "0") << app;
    }
  }
}

TEST (AppCommandLine, UnknownFlagExitsTwoWithTheNearestFlag)
{
  for (const auto& app : kApps) {
    const AppRun r = runApp (app, "--no-such-flag 3");
    EXPECT_EQ (r.status, 2) << app << "\n" << r.output;
    EXPECT_NE (r.output.find ("unknown option '--no-such-flag'"), std::string::npos)
        << app << "\n"
        << r.output;
  }
  // A near miss is not guessed ("--thread" used to run with 1 thread) but named.
  const AppRun r = runApp ("mchmm_describe", "mesh.off -o x.pcd --thread 2");
  EXPECT_EQ (r.status, 2) << r.output;
  EXPECT_NE (r.output.find ("did you mean '--threads'?"), std::string::npos)
      << r.output;
  const AppRun s = runApp ("mchmm_make_scenes", "--models cat -o x --nosie 2");
  EXPECT_EQ (s.status, 2) << s.output;
  EXPECT_NE (s.output.find ("did you mean '--noise'?"), std::string::npos) << s.output;
}

TEST (AppCommandLine, StrayArgumentsAndBadNumbersExitTwo)
{
  EXPECT_EQ (runApp ("mchmm_describe", "a.off b.off -o x.pcd").status, 2);
  EXPECT_EQ (runApp ("mchmm_describe", "-o x.pcd").status, 2); // no mesh
  EXPECT_EQ (runApp ("mchmm_describe", "a.off -o x.pcd --support-ratio abc").status, 2);
  EXPECT_EQ (runApp ("mchmm_describe", "a.off -o x.pcd --threads -1").status, 2);
  EXPECT_EQ (runApp ("mchmm_describe", "a.off -o x.pcd --preset nope").status, 2);
  EXPECT_EQ (runApp ("mchmm_register", "only_one_view.ply -o out").status, 2);
  EXPECT_EQ (runApp ("mchmm_make_scenes", "--models cat -o x --noise abc").status, 2);
  EXPECT_EQ (runApp ("mchmm_make_scenes", "--models cat -o x --count 0").status, 2);
  EXPECT_EQ (runApp ("mchmm_eval_tosca", "stray --out r.json").status, 2);
  EXPECT_EQ (runApp ("mchmm_eval_tosca", "--out r.json --score nope").status, 2);
  EXPECT_EQ (runApp ("mchmm_eval_tosca", "--out r.json --radius-scale shot:0").status,
             2);
  EXPECT_EQ (runApp ("mchmm_eval_tosca", "--out r.json --radius-scale zzz:1").status,
             2);
  EXPECT_EQ (runApp ("mchmm_eval_tosca", "--out r.json --radius-scale abc").status, 2);
  EXPECT_EQ (runApp ("mchmm_eval_tosca", "--out r.json --csls -1").status, 2);
  EXPECT_EQ (runApp ("mchmm_eval_tosca", "--out r.json --si2-radius-ratio abc").status,
             2);
  for (const char* smoothing : {"abc", "-1", "2x", "nan"})
    EXPECT_EQ (runApp ("mchmm_eval_tosca",
                       std::string ("--out r.json --baseline-smoothing ") + smoothing)
                   .status,
               2)
        << smoothing;
  EXPECT_EQ (
      runApp ("mchmm_register", "a.ply b.ply -o out --icp-objective nope").status, 2);
  EXPECT_EQ (runApp ("mchmm_recognize", "--scene s.ply -o r.json").status, 2); // models
  EXPECT_EQ (runApp ("mchmm_eval_recognition", "--scenes d --models m").status, 2);
  EXPECT_EQ (runApp ("mchmm_eval_recognition",
                     "--scenes d --models m -o r.json --baselines shot,sift")
                 .status,
             2);
  EXPECT_EQ (runApp ("mchmm_eval_recognition",
                     "--scenes d --models m -o r.json --baseline-gc-threshold 1")
                 .status,
             2);
  EXPECT_EQ (
      runApp ("mchmm_recognize", "--models m --scene s -o r.json --descriptor sift")
          .status,
      2);
  EXPECT_EQ (runApp ("mchmm_match", "a.pcd -o m.csv").status, 2); // one input
  EXPECT_EQ (runApp ("mchmm_match", "a.pcd b.pcd c.pcd -o m.csv").status, 2);
  // A missing input is an error with a message, not a crash.
  const AppRun r =
      runApp ("mchmm_describe", "no_such_mesh.off -o /tmp/pcl_mchmm_x.pcd");
  EXPECT_EQ (r.status, 1) << r.output;
  EXPECT_NE (r.output.find ("error"), std::string::npos) << r.output;
}

TEST (AppCommandLine, HelpStatesTheDescriptorDefaultsOfTheCode)
{
  const features::MCHMMSettings d;
  for (const std::string app : {"mchmm_describe", "mchmm_eval_tosca"}) {
    auto h = helpDefaults (runApp (app, "--help").output);
    EXPECT_EQ (h["support-ratio"], apps::formatDefault (d.support_ratio)) << app;
    EXPECT_EQ (h["max-keypoints"], apps::formatDefault (d.saliency.max_keypoints));
    EXPECT_EQ (h["curvature-radius-ratio"],
               apps::formatDefault (d.curvature_radius_ratio));
    EXPECT_EQ (h["smoothing-scale"], apps::formatDefault (d.smoothing_scale));
    EXPECT_EQ (h["hmm-restarts"], apps::formatDefault (d.hmm.restarts));
    EXPECT_EQ (h["hmm-iterations"], apps::formatDefault (d.hmm.max_iterations));
    EXPECT_EQ (h["kmeans-restarts"], apps::formatDefault (d.hmm.kmeans_restarts));
    EXPECT_EQ (h["observations"], geodesic::toString (d.observations.rows));
  }
  EXPECT_EQ (helpDefaults (runApp ("mchmm_eval_tosca", "--help").output)["score"],
             hmm::toString (hmm::ScoreMatrixSettings().type));
  // Registration: preset v1 with its own adjustments, stated once each.
  features::MCHMMSettings r = features::MCHMMSettings::v1();
  apps::registrationDescriptorDefaults (r);
  const std::string help = runApp ("mchmm_register", "--help").output;
  auto h = helpDefaults (help);
  EXPECT_EQ (h["max-keypoints"], apps::formatDefault (r.saliency.max_keypoints));
  EXPECT_EQ (h["kmeans-restarts"], apps::formatDefault (r.hmm.kmeans_restarts));
  EXPECT_EQ (h["hmm-iterations"], apps::formatDefault (r.hmm.max_iterations));
  EXPECT_EQ (h["saliency-threshold"], apps::formatDefault (r.saliency.threshold));
  EXPECT_EQ (h["observations"], geodesic::toString (r.observations.rows));
  EXPECT_EQ (h["prefilter"], "10");
  for (const std::string flag :
       {"--max-keypoints", "--kmeans-restarts", "--hmm-iterations"}) {
    const auto first = help.find (flag + " ");
    EXPECT_EQ (help.find (flag + " ", first + 1), std::string::npos) << flag;
  }
}

TEST (AppCommandLine, HelpStatesTheRecognitionAndSceneDefaultsOfTheCode)
{
  const recognition::RecognitionSettings d;
  for (const std::string app : {"mchmm_recognize", "mchmm_eval_recognition"}) {
    auto h = helpDefaults (runApp (app, "--help").output);
    EXPECT_EQ (h["support-radius"], apps::formatDefault (d.support_radius)) << app;
    EXPECT_EQ (h["model-keypoints"], apps::formatDefault (d.model_keypoints));
    EXPECT_EQ (h["scene-keypoints"], apps::formatDefault (d.scene_keypoints));
    EXPECT_EQ (h["prefilter"], apps::formatDefault (d.score.prefilter_top_k));
    EXPECT_EQ (h["verify-fraction"],
               apps::formatDefault (d.verification.min_visible_fraction));
    EXPECT_EQ (h["kmeans-restarts"],
               apps::formatDefault (d.descriptor.hmm.kmeans_restarts));
    EXPECT_EQ (h["curvature-ratio"],
               apps::formatDefault (d.descriptor.curvature_radius_ratio));
    EXPECT_EQ (h["cache"], apps::defaultCacheDir());
    EXPECT_EQ (h["baseline-scene-sampling"],
               apps::formatDefault (d.baseline.scene_sampling_ratio));
    EXPECT_EQ (h["baseline-hypotheses"],
               apps::formatDefault (d.baseline.hypotheses_per_model));
    EXPECT_EQ (h["shot-radius"], apps::formatDefault (d.baseline.shot_radius_ratio));
  }
  const recognition::SceneSettings s;
  auto h = helpDefaults (runApp ("mchmm_make_scenes", "--help").output);
  EXPECT_EQ (h["seed"], apps::formatDefault (s.seed));
  EXPECT_EQ (h["width"], apps::formatDefault (s.width));
  EXPECT_EQ (h["noise"], apps::formatDefault (s.noise_sigma));
  EXPECT_EQ (h["standoff"], apps::formatDefault (s.standoff));
  EXPECT_EQ (h["size-range"],
             apps::formatDefault (s.min_diagonal) + "," +
                 apps::formatDefault (s.max_diagonal));
}

TEST (AppCommandLine, CacheFollowsXdgCacheHome)
{
  setenv ("XDG_CACHE_HOME", "/somewhere/cache", 1);
  EXPECT_EQ (apps::defaultCacheDir(), "/somewhere/cache/pcl_mchmm/models");
  setenv ("XDG_CACHE_HOME", "relative", 1); // not absolute: ignored, as the spec says
  setenv ("HOME", "/home/someone", 1);
  EXPECT_EQ (apps::defaultCacheDir(), "/home/someone/.cache/pcl_mchmm/models");
}

TEST (AppCommandLine, ThreadsZeroMeansAllCoresOrOmpNumThreadsAndIsClamped)
{
  const int cores =
      std::max (1, static_cast<int> (std::thread::hardware_concurrency()));
  unsetenv ("OMP_NUM_THREADS");
  EXPECT_EQ (apps::resolveThreads (0), cores);
  EXPECT_EQ (apps::resolveThreads (1000), cores);
  EXPECT_EQ (apps::resolveThreads (1), 1);
  setenv ("OMP_NUM_THREADS", "1", 1);
  EXPECT_EQ (apps::resolveThreads (0), 1);
  unsetenv ("OMP_NUM_THREADS");
}

TEST (AppCommandLine, MeshMayStandAnywhereAndThreadsAreClamped)
{
  const std::string mesh = dataPath ("models/mushroom.off");
  if (!fileExists (mesh))
    GTEST_SKIP() << "no " << mesh;
  const std::string out = scratchPath ("pcl_mchmm_cli_test", ".pcd").string();
  const int cores =
      std::max (1, static_cast<int> (std::thread::hardware_concurrency()));
  // Flags first, the mesh last; --threads far above the cores.
  const AppRun r = runApp ("mchmm_describe",
                           "--threads 64 -o " + out + " --max-keypoints 2 " + mesh);
  EXPECT_EQ (r.status, 0) << r.output;
  EXPECT_NE (r.output.find ("(" + std::to_string (cores) + " thread(s))"),
             std::string::npos)
      << r.output;
  EXPECT_NE (r.output.find ("described 2 of 2 keypoints"), std::string::npos)
      << r.output;
  EXPECT_TRUE (std::filesystem::exists (out));
  std::filesystem::remove (out);
  std::filesystem::remove (scratchPath ("pcl_mchmm_cli_test", "_keypoints.pcd"));
}

TEST (AppCommandLine, MatchFindsEveryKeypointOfAMeshOnItselfAndTheIdentityPose)
{
  const std::string mesh = dataPath ("models/mushroom.off");
  if (!fileExists (mesh))
    GTEST_SKIP() << "no " << mesh;
  const std::filesystem::path dir = scratchPath ("pcl_mchmm_cli_match_test");
  std::filesystem::create_directories (dir);
  const std::string sig = (dir / "sig.pcd").string();
  ASSERT_EQ (
      runApp ("mchmm_describe", mesh + " -o " + sig + " --max-keypoints 20").status, 0);
  const std::string kp = (dir / "sig_keypoints.pcd").string();
  const std::string out = (dir / "matches.json").string();
  const AppRun r = runApp ("mchmm_match",
                           sig + " " + sig + " -o " + out + " --source-keypoints " +
                               kp + " --target-keypoints " + kp);
  ASSERT_EQ (r.status, 0) << r.output;
  std::ifstream in (out);
  const nlohmann::json json = nlohmann::json::parse (in);
  const auto& matches = json["correspondences"];
  ASSERT_EQ (matches.size(), 20u) << json.dump();
  for (const auto& m : matches) {
    EXPECT_EQ (m["source"], m["target"]); // a signature is nearest to itself
    EXPECT_TRUE (m["inlier"].get<bool>());
  }
  // (With 6 keypoints the a-contrario test calls 6 of 6 inliers chance: too few.)
  ASSERT_TRUE (json["ransac"]["converged"].get<bool>()) << json.dump();
  const auto& pose = json["ransac"]["target_from_source_row_major"];
  for (int i = 0; i < 16; ++i)
    EXPECT_NEAR (pose[i].get<double>(), i % 5 == 0 ? 1.0 : 0.0, 1e-4) << i;
  // CSV is the other format: a header and one row per match.
  const std::string csv = (dir / "matches.csv").string();
  ASSERT_EQ (runApp ("mchmm_match", sig + " " + sig + " -o " + csv).status, 0);
  std::ifstream csv_in (csv);
  std::string line;
  int rows = 0;
  std::getline (csv_in, line);
  EXPECT_EQ (line, "source,target,cost");
  while (std::getline (csv_in, line))
    ++rows;
  EXPECT_EQ (rows, 20);
  std::filesystem::remove_all (dir);
}

namespace {

/// Parses `args` (after the program name) with the descriptor flags on `settings`.
std::optional<int>
parseDescriptor (
    std::vector<std::string> args,
    features::MCHMMSettings& settings,
    const std::function<void (features::MCHMMSettings&)>& app_defaults = nullptr)
{
  args.insert (args.begin(), "app");
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back (a.data());
  apps::CommandLine cli ("[options]", "test");
  apps::addDescriptorOptions (cli, settings, app_defaults);
  return cli.parse (static_cast<int> (argv.size()), argv.data());
}

} // namespace

/// The ring flags alone (apps::addRingOptions, which the recognition apps add to
/// their own settings): unnamed ones leave the rings as they were.
TEST (AppCommandLine, RingFlagsChangeOnlyWhatIsGiven)
{
  const auto parse = [] (std::vector<std::string> args, geodesic::RingSettings& rings) {
    args.insert (args.begin(), "app");
    std::vector<char*> argv;
    for (auto& a : args)
      argv.push_back (a.data());
    apps::CommandLine cli ("[options]", "test");
    apps::addRingOptions (cli, rings);
    return cli.parse (static_cast<int> (argv.size()), argv.data());
  };
  const geodesic::RingSettings v1 = features::MCHMMSettings::v1().rings;
  geodesic::RingSettings rings = v1;
  ASSERT_FALSE (
      parse ({"--ring-contours", "circular", "--refinement-target", "1.5"}, rings));
  EXPECT_TRUE (rings.circular_contours);
  EXPECT_EQ (rings.refinement_target, 1.5);
  EXPECT_EQ (rings.refinement, v1.refinement);
  EXPECT_EQ (rings.point_source_update, v1.point_source_update);
  rings = v1;
  ASSERT_FALSE (parse ({}, rings));
  EXPECT_EQ (rings.circular_contours, v1.circular_contours);
  EXPECT_EQ (rings.refinement_target, v1.refinement_target);
  EXPECT_EQ (parse ({"--ring-contours", "bezier"}, rings), std::optional<int> (2));
  // The patch: v1's geodesic ball unless --ring-patch says otherwise.
  EXPECT_FALSE (v1.euclidean_patch);
  EXPECT_TRUE (geodesic::RingSettings().euclidean_patch);
  rings = v1;
  ASSERT_FALSE (parse ({"--ring-patch", "euclidean"}, rings));
  EXPECT_TRUE (rings.euclidean_patch);
  ASSERT_FALSE (parse ({"--ring-patch", "geodesic"}, rings));
  EXPECT_FALSE (rings.euclidean_patch);
  EXPECT_EQ (parse ({"--ring-patch", "kd-tree"}, rings), std::optional<int> (2));
}

TEST (AppCommandLine, PresetFirstThenTheFlagsGiven)
{
  features::MCHMMSettings s;
  ASSERT_FALSE (parseDescriptor ({"--preset", "paper", "--smoothing-scale", "2"}, s));
  const features::MCHMMSettings paper = features::MCHMMSettings::paper();
  EXPECT_EQ (s.observations.rows, paper.observations.rows);
  EXPECT_EQ (s.curvature_radius_ratio,
             paper.curvature_radius_ratio); // not the default's
  EXPECT_EQ (s.smoothing_scale, 2.0);       // the flag wins
  // --observations applies to the preset's rows, whatever the order on the line.
  features::MCHMMSettings t;
  ASSERT_FALSE (
      parseDescriptor ({"--observations", "si,bv,0,nd", "--preset", "paper"}, t));
  EXPECT_EQ (geodesic::toString (t.observations.rows), "si,bv,0,nd");
  // Registration's adjustments survive a preset; a flag given still wins.
  features::MCHMMSettings r = features::MCHMMSettings::v1();
  ASSERT_FALSE (parseDescriptor ({"--preset", "default", "--max-keypoints", "50"},
                                 r,
                                 apps::registrationDescriptorDefaults));
  EXPECT_EQ (r.saliency.threshold, 0.02);
  EXPECT_EQ (r.hmm.kmeans_restarts, 3);
  EXPECT_EQ (r.saliency.max_keypoints, 50);
  EXPECT_EQ (r.observations.rows, features::MCHMMSettings().observations.rows);
  // Registration's rings are its own (the point-source march, graded refinement, linear
  // contours), whatever the preset; the paper preset's are the first wave's, and flags
  // override either.
  EXPECT_EQ (r.rings.refinement, geodesic::PatchRefinement::Graded);
  EXPECT_TRUE (r.rings.point_source_update);
  EXPECT_FALSE (r.rings.circular_contours);
  EXPECT_EQ (r.rings.refinement_target, 1.0);
  EXPECT_EQ (r.rings.refinement_grading, 0.25);
  EXPECT_FALSE (r.rings.euclidean_patch);
  features::MCHMMSettings p;
  ASSERT_FALSE (parseDescriptor ({"--preset", "paper"}, p));
  EXPECT_EQ (p.rings.refinement, geodesic::PatchRefinement::Uniform);
  EXPECT_EQ (p.rings.refinement_target, 0.5);
  EXPECT_FALSE (p.rings.point_source_update);
  EXPECT_FALSE (p.rings.circular_contours);
  ASSERT_FALSE (parseDescriptor ({"--preset",
                                  "paper",
                                  "--ring-refinement",
                                  "graded",
                                  "--fmm-update",
                                  "point-source",
                                  "--ring-contours",
                                  "circular"},
                                 p));
  EXPECT_EQ (p.rings.refinement, geodesic::PatchRefinement::Graded);
  EXPECT_TRUE (p.rings.point_source_update);
  EXPECT_TRUE (p.rings.circular_contours);
  EXPECT_EQ (p.rings.refinement_target, 0.5);
  EXPECT_EQ (parseDescriptor ({"--ring-refinement", "coarse"}, p),
             std::optional<int> (2));
  EXPECT_EQ (parseDescriptor ({"--fmm-update", "exact"}, p), std::optional<int> (2));
  EXPECT_EQ (parseDescriptor ({"--ring-contours", "spline"}, p),
             std::optional<int> (2));
  features::MCHMMSettings u;
  EXPECT_EQ (parseDescriptor ({"--preset", "nope"}, u), std::optional<int> (2));
  EXPECT_EQ (parseDescriptor ({"--hmm-states", "six"}, u), std::optional<int> (2));
}

TEST (AppCommandLine, DescribeSeveralMeshesIntoAFolderWithOneSharedDk)
{
  const std::string a = dataPath ("models/mushroom.off"),
                    b = dataPath ("models/cow.off");
  if (!fileExists (a) || !fileExists (b))
    GTEST_SKIP() << "no " << a << " or " << b;
  const std::filesystem::path dir = scratchPath ("pcl_mchmm_cli_several_test");
  std::filesystem::remove_all (dir);
  std::filesystem::create_directories (dir);
  {
    std::ofstream list (dir / "list.txt");
    list << b << "\n";
  }
  const AppRun r = runApp ("mchmm_describe",
                           a + " --list " + (dir / "list.txt").string() +
                               " --max-keypoints 3 -o " + (dir / "out").string());
  ASSERT_EQ (r.status, 0) << r.output;
  for (const std::string name : {"mushroom", "cow"}) {
    EXPECT_TRUE (std::filesystem::exists (dir / "out" / (name + ".pcd"))) << name;
    EXPECT_TRUE (std::filesystem::exists (dir / "out" / (name + "_keypoints.pcd")));
  }
  // Both meshes are described with the first one's d_K.
  const std::regex dk (R"(support radius d_K = ([0-9.e+-]+))");
  std::vector<std::string> values;
  for (std::sregex_iterator it (r.output.begin(), r.output.end(), dk), end; it != end;
       ++it)
    values.push_back ((*it)[1]);
  ASSERT_EQ (values.size(), 2u) << r.output;
  EXPECT_EQ (values[0], values[1]);
  std::filesystem::remove_all (dir);
}

/// Issue #21's output hazards in mchmm_describe: --keypoints-out naming the signature
/// file is refused before anything is written, and the default keypoint file takes
/// the extension off the file name, not off a dotted folder.
TEST (AppCommandLine, DescribeOutputsNeverReplaceEachOtherOrLeaveTheirFolder)
{
  const std::string mesh = dataPath ("models/mushroom.off");
  if (!fileExists (mesh))
    GTEST_SKIP() << "no " << mesh;
  const std::filesystem::path dir = scratchPath ("pcl_mchmm_cli_outputs_test");
  std::filesystem::remove_all (dir);
  std::filesystem::create_directories (dir / "run.v1.2");
  const std::string same = (dir / "sig.pcd").string();
  AppRun r = runApp ("mchmm_describe",
                     mesh + " --max-keypoints 3 -o " + same + " --keypoints-out " +
                         (dir / "." / "sig.pcd").string());
  EXPECT_EQ (r.status, 2) << r.output;
  EXPECT_NE (r.output.find ("name the same file"), std::string::npos) << r.output;
  EXPECT_FALSE (std::filesystem::exists (same));

  r = runApp ("mchmm_describe",
              mesh + " --max-keypoints 3 -o " + (dir / "run.v1.2" / "sig").string());
  ASSERT_EQ (r.status, 0) << r.output;
  EXPECT_TRUE (std::filesystem::exists (dir / "run.v1.2" / "sig"));
  EXPECT_TRUE (std::filesystem::exists (dir / "run.v1.2" / "sig_keypoints.pcd"));
  EXPECT_FALSE (std::filesystem::exists (dir / "run.v1_keypoints.pcd"));
  std::filesystem::remove_all (dir);
}

/// mchmm_register exits non-zero when no pair of views registers (here: two flat
/// sheets, which have no salient keypoint and no shape to match).
TEST (AppCommandLine, RegisterFailsWhenNoPairRegisters)
{
  const std::filesystem::path dir = scratchPath ("pcl_mchmm_cli_register_fail_test");
  std::filesystem::remove_all (dir);
  std::filesystem::create_directories (dir);
  std::string views;
  for (int v = 0; v < 2; ++v) {
    mesh::TriangleMesh plane = mesh::makeGridPlane (1.0, 30, 0.0, 1 + v);
    pcl::PolygonMesh out;
    io::fromTriangleMesh (plane, out);
    const std::string path = (dir / ("sheet" + std::to_string (v) + ".ply")).string();
    ASSERT_TRUE (io::savePolygonMesh (path, out));
    views += " " + path;
  }
  const AppRun r =
      runApp ("mchmm_register", views + " --no-cache -o " + (dir / "out").string());
  EXPECT_NE (r.status, 0) << r.output;
  EXPECT_NE (r.output.find ("error"), std::string::npos) << r.output;
  std::filesystem::remove_all (dir);
}

TEST (AppCommandLine, AnExceptionEndsInAMessageAndExitOne)
{
  // std::filesystem::directory_iterator throws on a missing folder: the app's one
  // exception boundary turns that into a message and exit status 1, not an abort.
  const AppRun r = runApp ("mchmm_eval_recognition",
                           "--scenes /nonexistent/pcl_mchmm --models m -o /tmp/r.json");
  EXPECT_EQ (r.status, 1) << r.output;
  EXPECT_NE (r.output.find ("error (file system)"), std::string::npos) << r.output;
}

TEST (AppCommandLine, GeneratedScenesAndTheRecognizerAgreeByDefault)
{
  // Issue #17: the documented commands, run as written (no size flags), must give a
  // working benchmark: the generator places every model at the size the recognizer
  // scales its library to, and scenes made at another size are refused, not scored.
  for (const char* m : {"armadillo", "bull"})
    if (!fileExists (dataPath (std::string ("models/") + m + ".off")))
      GTEST_SKIP() << "no models/" << m << ".off";
  const std::filesystem::path dir = scratchPath ("pcl_mchmm_cli_scenes_test");
  std::filesystem::remove_all (dir);
  const std::string scenes = (dir / "scenes").string(),
                    other = (dir / "other").string();
  ASSERT_EQ (runApp ("mchmm_make_scenes",
                     "--models armadillo bull --count 2 --seed 1 -o " + scenes)
                 .status,
             0);
  const AppRun r =
      runApp ("mchmm_eval_recognition",
              "--scenes " + scenes + " --models armadillo bull --no-baseline --out " +
                  (dir / "r.json").string() + " --cache " + (dir / "cache").string());
  ASSERT_EQ (r.status, 0) << r.output;
  std::ifstream in (dir / "r.json");
  const nlohmann::json result = nlohmann::json::parse (in);
  EXPECT_EQ (result["model_size"].get<double>(), recognition::kDefaultModelDiagonal);
  EXPECT_EQ (result["scenes"].get<int>(), 2);
  // Both models are in both scenes (a 2-model library gives all its models); at the
  // right scale the clearly visible ones are found, with no false positive.
  EXPECT_GT (result["rate_all"].get<double>(), 0.49) << r.output;
  EXPECT_EQ (result["false_positives"].get<int>(), 0) << r.output;

  ASSERT_EQ (
      runApp ("mchmm_make_scenes",
              "--models armadillo bull --count 1 --seed 1 --size-range 150,400 -o " +
                  other)
          .status,
      0);
  const AppRun mismatch =
      runApp ("mchmm_eval_recognition",
              "--scenes " + other + " --models armadillo bull --no-baseline --out " +
                  (dir / "r2.json").string());
  EXPECT_EQ (mismatch.status, 2) << mismatch.output;
  EXPECT_NE (mismatch.output.find ("--model-size"), std::string::npos);
  EXPECT_FALSE (std::filesystem::exists (dir / "r2.json"));
  std::filesystem::remove_all (dir);
}

TEST (AppCommandLine, MultiviewSetsCarryTheirExactGroundTruth)
{
  // Bad arguments exit 2.
  EXPECT_EQ (runApp ("mchmm_make_multiview", "--model dino -o x --views 2").status, 2);
  EXPECT_EQ (
      runApp ("mchmm_make_multiview", "--model dino -o x --elevations 1,a").status, 2);
  EXPECT_EQ (runApp ("mchmm_make_multiview", "-o x").status, 2);
  const std::string model = dataPath ("models/dino.off");
  if (!fileExists (model))
    GTEST_SKIP() << "no " << model;
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("mchmm_multiview_test_" + std::to_string (::getpid())))
                              .string();
  const AppRun r = runApp ("mchmm_make_multiview",
                           "--model " + model + " --views 4 --noise 0 -o " + dir);
  ASSERT_EQ (r.status, 0) << r.output;
  std::vector<mesh::ScanPose> poses;
  std::string error;
  ASSERT_TRUE (mesh::readStanfordConf (dir + "/truth.conf", poses, &error)) << error;
  ASSERT_EQ (poses.size(), 4u);
  // Every range point, moved by its view's true pose, lies on the scaled, centred model
  // (noise 0: within the distance of a surface point to the nearest model vertex).
  mesh::TriangleMesh dino;
  ASSERT_TRUE (io::loadTriangleMesh (model, dino, &error)) << error;
  const double scale = 0.25 / dino.boundingBoxDiagonal(); // metres: --size-mm 250
  const Eigen::Vector3d centre = scale * dino.boundingBox().center();
  // The scaled surface sampled every <= 0.4 mm (barycentric grid per face).
  pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& f : dino.faces()) {
    const Eigen::Vector3d a = scale * dino.vertex (f[0]) - centre,
                          b = scale * dino.vertex (f[1]) - centre,
                          c = scale * dino.vertex (f[2]) - centre;
    const double longest = std::max ({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int k = std::max (1, static_cast<int> (std::ceil (longest / 0.0004)));
    for (int i = 0; i <= k; ++i)
      for (int j = 0; i + j <= k; ++j) {
        const Eigen::Vector3d p = a + (b - a) * i / k + (c - a) * j / k;
        surface->push_back (pcl::PointXYZ (p.x(), p.y(), p.z()));
      }
  }
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (surface);
  const double tolerance = 0.001; // 1 mm; a wrong pose convention is centimetres off
  for (const auto& pose : poses) {
    pcl::PointCloud<pcl::PointXYZ> view;
    ASSERT_EQ (pcl::io::loadPCDFile (dir + "/" + pose.file, view), 0) << pose.file;
    EXPECT_GT (view.height, 1u); // organized, like a range image
    int points = 0, near = 0;
    pcl::Indices nn (1);
    std::vector<float> d2 (1);
    for (const auto& p : view) {
      if (!std::isfinite (p.x))
        continue;
      ++points;
      const Eigen::Vector3d w = pose.scan_to_world * p.getVector3fMap().cast<double>();
      pcl::PointXYZ q (w.x(), w.y(), w.z());
      tree.nearestKSearch (q, 1, nn, d2);
      near += std::sqrt (d2[0]) < tolerance;
    }
    EXPECT_GT (points, 2000) << pose.file;
    EXPECT_GT (near, 0.99 * points) << pose.file;
  }
  std::filesystem::remove_all (dir);
}

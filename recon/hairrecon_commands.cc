#include "recon/hairrecon_commands.h"

#include <cstdio>

#include "formats/cameras.h"
#include "formats/cli_parse.h"
#include "formats/errors.h"
#include "recon/camera_summary.h"

namespace hair {

int RunCameras(int argc, char** argv) {
  CLI::App app("Check a cameras.json and print its frames, intrinsics, camera azimuths and distances.", argv[0]);
  std::string input;
  bool json = false;
  std::array<double, 3> head_centre{0.0, 1.72, 0.0};
  app.add_option("file", input, "cameras.json (renderer ground truth or reconstruction estimate)")->required();
  app.add_option("--head-centre", head_centre, "Head centre in metres (x y z)")->expected(3);
  app.add_flag("--json", json, "Print JSON instead of text");
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  const CameraRig rig = ReadCamerasJson(input);
  std::fputs(FormatCameraSummary(rig, SummarizeCameras(rig, head_centre), json).c_str(), stdout);
  return kExitOk;
}

std::span<const Command> HairreconCommands() {
  static const Command commands[] = {
      {"cameras", "Check a cameras.json; print intrinsics, azimuth span and distances", &RunCameras},
  };
  return commands;
}

}  // namespace hair

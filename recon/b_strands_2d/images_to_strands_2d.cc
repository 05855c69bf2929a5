#include "recon/b_strands_2d/images_to_strands_2d.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <numeric>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "formats/image_files.h"
#include "recon/stage_runner.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

void Strands2dStageOptions::Check() const {
  segmentation.Check();
  orientation.Check();
  strands_2d.Check();
  if (!(min_hair_area >= 0 && min_hair_area < 1)) throw ValueError("hair: the least hair area must be in [0, 1) of the mean");
  if (!(strand_frame_step >= 1 && strand_frame_step <= 180)) throw ValueError("hair: the strand frame step must be in [1, 180] degrees");
  crown_cover.Check();
}

json Strands2dStageOptions::ToJson() const {
  return {{"min_hair_area", min_hair_area}, {"strand_frame_step_degrees", strand_frame_step},
          {"segmentation",
           {{"work_width", segmentation.work_width}, {"network", segmentation.network}, {"network_checksum", NetworkChecksum(segmentation.network)},
            {"network_input", segmentation.network_input},
            {"head_crop", segmentation.head_crop}, {"head_crop_below", segmentation.head_crop_below},
            {"mirror_average", segmentation.mirror_average}, {"refine_by_cut", segmentation.refine_by_cut},
            {"person_margin", segmentation.person_margin},
            {"keep_hair_coloured_outside_person", segmentation.keep_hair_coloured_outside_person}, {"hair_colour_levels", segmentation.hair_colour_levels},
            {"texture_orientation", segmentation.orientation.ToJson()}}},
          {"orientation", orientation.ToJson()}};
}

namespace {

HairCues CuesFor(const HeadShapeResult& head, std::size_t camera, const std::optional<SkinColour>& skin) {
  const CameraRig& rig = head.alignment.cameras;
  const std::size_t frame = head.camera_frame[camera];
  HairCues cues;
  cues.person = head.masks[frame];
  cues.skin = skin;
  const double azimuth = std::abs(head.alignment.azimuths[camera]) * 180 / std::numbers::pi;
  ProjectCranium(rig, camera, cues);  // The head's place seeds the cut in a frame without a face.
  if (head.faces[frame]) {
    cues.face.assign(head.faces[frame]->landmarks.begin(), head.faces[frame]->landmarks.end());
  }
  // Without a detected face only the head's position is used: the generic head's landmarks,
  // projected with a head frame a few degrees off, put the skin model on hair.
  cues.back_view = azimuth > 110;
  return cues;
}

// The video's skin colour, from its surest face, for the frames without one.
std::optional<SkinColour> VideoSkinColour(const HeadShapeResult& head) {
  std::optional<SkinColour> skin;
  double surest = -1e9;
  for (std::size_t k = 0; k < head.faces.size(); ++k) {
    if (head.faces[k] && head.faces[k]->score > surest) {
      surest = head.faces[k]->score;
      skin = FaceSkinColour(std::vector<cv::Point2f>(head.faces[k]->landmarks.begin(), head.faces[k]->landmarks.end()), 1.0, head.images[k]);
    }
  }
  return skin;
}

// One frame every `step` of azimuth over the covered range, nearest to each target, no repeats.
std::vector<std::size_t> StrandCameras(const HeadShapeResult& head, const std::vector<int>& used, double step) {
  const std::size_t cameras = used.size();
  std::vector<std::size_t> chosen;
  for (double target = head.alignment.azimuth_min; target <= head.alignment.azimuth_max + 1e-9; target += step) {
    std::size_t best = cameras;
    for (std::size_t c = 0; c < cameras; ++c) {
      if (used[c] && (best == cameras || std::abs(head.alignment.azimuths[c] - target) < std::abs(head.alignment.azimuths[best] - target))) best = c;
    }
    if (best < cameras && std::find(chosen.begin(), chosen.end(), best) == chosen.end()) chosen.push_back(best);
  }
  return chosen;
}

}  // namespace

Strands2dResult RunImagesToStrands2d(const HeadShapeResult& head, const Strands2dStageOptions& options, StageRunner& runner) {
  options.Check();
  const fs::path& output = runner.folder();
  const std::size_t cameras = head.alignment.cameras.frames.size();
  json& report = runner.Report();
  Strands2dResult r;

  // The video's skin colour: the masks' cut and the crown's check below both compare with it.
  const std::optional<SkinColour> skin = VideoSkinColour(head);

  // 1. Hair probabilities (the paper's appendix A classifier; here hair_segmentation.h).
  runner.Run({"hair masks", options.ToJson(), {"hair_masks"}, [&] {
                r.hair.resize(cameras);
                std::atomic<std::size_t> done{0};
                tbb::parallel_for(std::size_t(0), cameras, [&](std::size_t c) {
                  r.hair[c] = SegmentHair(head.images[head.camera_frame[c]], CuesFor(head, c, skin), options.segmentation);
                  if (runner.callbacks().progress) runner.callbacks().progress(++done, cameras);
                });
                fs::create_directories(output / "hair_masks");
                std::vector<double> areas(cameras);
                for (std::size_t c = 0; c < cameras; ++c) {
                  cv::Mat png;
                  r.hair[c].convertTo(png, CV_8U, 255);
                  WritePngAtomically(png, output / "hair_masks" / NumberedPngName("hair", long(c)));
                  areas[c] = cv::countNonZero(r.hair[c] > 0.5f);
                }
                const double mean_area = std::accumulate(areas.begin(), areas.end(), 0.0) / double(std::max<std::size_t>(1, cameras));
                if (mean_area <= 0) throw ValueError("hair: no hair found in any frame");
                r.used.resize(cameras);
                for (std::size_t c = 0; c < cameras; ++c) r.used[c] = areas[c] >= options.min_hair_area * mean_area;
                report["frames_dropped"] = std::size_t(std::count(r.used.begin(), r.used.end(), 0));
                report["mean_hair_pixels"] = mean_area;
              }, kAlwaysCompute});

  // Something worn over the crown: the network leaves a hat out of the hair, as its training
  // masks do, and part D must not take it for a head without hair on top.
  {
    std::vector<CrownCover> covers(cameras);
    tbb::parallel_for(std::size_t(0), cameras, [&](std::size_t c) {
      if (r.used[c] && options.crown_cover.enabled) covers[c] = CoveredCrown(head.images[head.camera_frame[c]], r.hair[c], CuesFor(head, c, skin), options.crown_cover);
    });
    json fractions = json::array();
    for (const CrownCover& cover : covers) {
      if (std::isnan(cover.fraction)) {
        fractions.push_back(nullptr);
        continue;
      }
      fractions.push_back(std::round(cover.fraction * 1000) / 1000);
      ++r.crown_frames;
      r.covered_frames += cover.fraction >= options.crown_cover.covered_fraction;
    }
    r.head_covered = r.crown_frames > 0 && double(r.covered_frames) >= options.crown_cover.frames_fraction * double(r.crown_frames);
    if (r.head_covered) {
      r.covered.resize(cameras);
      for (std::size_t c = 0; c < cameras; ++c) {
        if (std::isnan(covers[c].fraction) || covers[c].fraction < options.crown_cover.covered_fraction) continue;
        r.covered[c] = covers[c].covered;
        WritePngAtomically(r.covered[c], output / "hair_masks" / NumberedPngName("covered", long(c)));
      }
      runner.Warn("the crown is covered by something that is neither hair nor skin (a hat?) in " + std::to_string(r.covered_frames) + " of " +
                  std::to_string(r.crown_frames) + " frames: the hair under it is not seen, and what part D puts there comes from the database");
    }
    const CrownCoverOptions& o = options.crown_cover;
    report["crown_covered"] = {{"head_covered", r.head_covered}, {"frames_showing_crown", r.crown_frames}, {"frames_covered", r.covered_frames}, {"fractions", fractions},
                               {"options", {{"enabled", o.enabled}, {"crown_radius", o.crown_radius}, {"crown_bottom", o.crown_bottom}, {"cover_radius", o.cover_radius},
                                            {"skin_distance", o.skin_distance}, {"covered_fraction", o.covered_fraction}, {"frames_fraction", o.frames_fraction}}}};
  }

  // 2. 2D strands: one frame every pi/8 over the covered azimuths.
  runner.Run({"strands 2d", json::object(), {"strands_2d"}, [&] {
                r.strand_cameras = StrandCameras(head, r.used, options.strand_frame_step * std::numbers::pi / 180);
                fs::create_directories(output / "strands_2d");
                r.traced.resize(r.strand_cameras.size());
                tbb::parallel_for(std::size_t(0), r.strand_cameras.size(), [&](std::size_t i) {
                  const std::size_t c = r.strand_cameras[i];
                  const cv::Mat& image = head.images[head.camera_frame[c]];
                  const OrientationMap map = ComputeOrientationMap(image, options.orientation);
                  r.traced[i] = TraceStrands2d(map, r.hair[c], options.strands_2d);
                  WritePngAtomically(OrientationPicture(map, r.hair[c] > 0.5f), output / "strands_2d" / NumberedPngName("orientation", long(c)));
                  WritePngAtomically(StrandsPicture(image, r.traced[i]), output / "strands_2d" / NumberedPngName("strands", long(c)));
                });
                std::vector<std::size_t> counts;
                for (const auto& t : r.traced) counts.push_back(t.size());
                report["strand_frames"] = r.strand_cameras;
                report["strands_2d"] = counts;
              }, kAlwaysCompute});
  return r;
}

}  // namespace hair

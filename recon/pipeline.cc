#include "recon/pipeline.h"

#include "base/errors.h"
#include "formats/vec3.h"

namespace hair {

namespace {

// Part A's result moved into another frame (the refined head frame): the cameras, the hull's
// mesh, the landmarks and the depth maps (camera z, times the scale). The frames and masks are
// shared, not copied.
HeadShapeResult MovedHeadShape(const HeadShapeResult& head, const Similarity& move) {
  HeadShapeResult moved = head;
  moved.alignment.cameras = move.Apply(head.alignment.cameras);
  move.ApplyTo(moved.hull.mesh);
  for (auto& landmark : moved.alignment.landmarks) landmark = move.Apply(landmark);
  for (std::size_t c = 0; c < head.depths.size(); ++c) {
    cv::Mat scaled;  // A buffer of its own: the copy's Mat shares the original's pixels.
    if (!head.depths[c].empty()) head.depths[c].convertTo(scaled, CV_32F, move.scale);
    moved.depths[c] = scaled;
  }
  return moved;
}

}  // namespace

void ReconstructionOptions::Check() const {
  head_shape.Check();
  strands_2d.Check();
  face.Check();
  hair_strands.Check();
  report_options.Check();
  if (index.empty() && default_index) default_index_options.Check();
}

ReconstructionResult RunReconstruction(const std::filesystem::path& video, const std::filesystem::path& output, const ReconstructionOptions& options,
                                       const StageCallbacks& callbacks) {
  options.Check();
  StageRunner runner(output, callbacks);
  ReconstructionResult result;
  result.head_shape = RunRoughHeadShape(video, options.head_shape, runner);
  result.head_shape_stages = runner.records();
  result.head_shape_warnings = runner.warnings();
  result.index = options.index;
  if (options.head_shape.depth_maps && result.index.empty() && options.default_index) {
    // Only now, once part A has found a head: a bad video does not wait for the index.
    const DefaultIndex made = EnsureDefaultIndex(options.default_index_options, callbacks.stage, callbacks.progress);
    result.index = made.index;
    result.default_index_made = made.made;
  }
  if (options.head_shape.depth_maps) {
    const HeadShapeResult& head = result.head_shape;
    runner.Withdraw(kHairStrandsResults);
    runner.Withdraw(kFaceModelResults);
    nlohmann::json parameters = options.strands_2d.ToJson();
    parameters["face"] = options.face.ToJson();
    parameters.update(options.hair_strands.ToJson());
    runner.BeginSection("hair", parameters);
    try {
      if (head.depths.size() != head.alignment.cameras.frames.size()) throw ValueError("hair: stage B needs stage A's depth maps (run without --no-depth)");
      result.strands_2d = RunImagesToStrands2d(head, options.strands_2d, runner);
      result.face = RunFaceModel(head, *result.strands_2d, options.face, runner);
      HairStrandsOptions hair_options = options.hair_strands;
      hair_options.write_generic_head = !result.face.fit;  // The fitted head is written instead.
      hair_options.orientation = options.strands_2d.orientation;  // The masks' choice is checked against stage B's orientation maps.
      if (result.face.fit && options.face.refine_head_frame) {
        // Part D in the head frame the fitted head implies, its files moved back into stage A's.
        const Similarity to_head_frame = ImpliedHeadFrame(*result.face.fit);
        const Similarity into = to_head_frame.Inverse();
        const HeadShapeResult refined = MovedHeadShape(head, into);
        const HeadFit refined_fit = MovedHeadFit(*result.face.fit, into);
        runner.Report()["refined_head_frame"] = {{"scale", to_head_frame.scale},
                                                 {"rotation_deg", to_head_frame.RotationDegrees()},
                                                 {"head_centre_shift_m", Norm(Sub(to_head_frame.Apply(kHeadCentre), kHeadCentre))}};
        result.hair_strands = RunHairStrands(refined, *result.strands_2d, result.index, hair_options, runner, &refined_fit, &to_head_frame);
      } else {
        result.hair_strands = RunHairStrands(head, *result.strands_2d, result.index, hair_options, runner, result.face.fit ? &*result.face.fit : nullptr);
      }
      runner.WriteReport();
    } catch (const std::exception& e) {
      runner.WriteFailure(e.what());
      runner.Withdraw(kFaceModelResults);  // Stage B's results are not left, part C's among them.
      // The report shows stage A and the error; a failure of its own must not hide the run's.
      if (options.report) try {
          WriteRunReport(output, options.report_options);
        } catch (const std::exception&) {
        }
      throw;
    }
    result.hair_stages = runner.records();
    result.hair_warnings = runner.warnings();
  }
  runner.Finish();
  if (options.report) {
    if (callbacks.stage) callbacks.stage("report");
    result.report = WriteRunReport(output, options.report_options, callbacks.progress);
  }
  return result;
}

}  // namespace hair

#include "tools/hairrecon_commands.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "base/cli_parse.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "base/progress_bar.h"
#include "formats/camera_summary.h"
#include "formats/cameras.h"
#include "formats/image_files.h"
#include "formats/mesh.h"
#include "formats/strand_formats.h"
#include "index/hair_index.h"
#include "recon/b_strands_2d/hair_training_crops.h"
#include "recon/b_strands_2d/segment_images.h"
#include "recon/pipeline.h"
#include "retrieval/query_maker.h"
#include "retrieval/retrieve.h"
#include "scenes/render_scene.h"
#include "scenes/scene_set.h"
#include "scenes/wear.h"
#include "synth/procedural_head.h"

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

int RunQuery(int argc, char** argv) {
  CLI::App app("Rank the styles of an index by the strand distance (Eq. 1) to query strands; print the top K.", argv[0]);
  std::string index_path, strands_path, hull_path;
  bool json = false, no_prune = false;
  RetrievalOptions options;
  app.add_option("--index", index_path, "Index folder (hairindex build)")->required();
  app.add_option("--strands", strands_path, "Query strands in the head frame (any strand format; detected by content)")->required();
  app.add_option("--hull", hull_path, "The rough hair shape X_h (.obj .ply .off), for pruning");
  app.add_option("-k,--top", options.top_k, "Styles to list")->capture_default_str();
  app.add_option("--point-cap", options.point_cap, "Most one query point counts, metres")->capture_default_str();
  app.add_option("--jobs", options.jobs, "Worker threads (0: every core)")->capture_default_str();
  app.add_flag("--no-prune", no_prune, "Rank every style (no shape pruning)");
  app.add_flag("--exhaustive", options.exhaustive, "Rank every candidate by the exact Eq. 1 (the baseline; no fast stage)");
  app.add_option("--exact-candidates", options.exact_candidates, "Fast path: the fewest candidates the fast stage sends to the exact stage")->capture_default_str();
  app.add_option("--exact-ratio", options.exact_ratio, "Fast path: also every candidate whose fast score is within this factor of the K-th best (0: a fixed count)")->capture_default_str();
  bool hull_cut_below = false;
  app.add_flag("--hull-cut-below", hull_cut_below, "X_h was cut off below by the frames: bound the styles' height and area only from below");
  app.add_option("--align-rounds", options.align_rounds, "Move the query onto each exact candidate by its best translation first (rounds; 0: no move)")->capture_default_str();
  app.add_option("--fast-query-points", options.fast_query_points, "Fast path: query points the fast stage uses")->capture_default_str();
  app.add_flag("--json", json, "Print JSON");
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  options.prune = !no_prune;
  const HairIndex index(index_path);
  RetrievalQuery query;
  query.strands = SampleStrandsByArcLength(ReadHairModel(strands_path), index.sample_spacing());
  if (query.strands.size() == 0) throw ValueError(strands_path + ": no strand of two or more points");
  if (!hull_path.empty()) query.hull = ReadTriangleMesh(hull_path);
  query.hull_cut_below = hull_cut_below;
  const RetrievalResult result = Retrieve(index, query, options);
  if (json) {
    nlohmann::json out{{"styles", result.styles}, {"candidates", result.candidates}, {"abandoned", result.abandoned}, {"exact", result.exact},
                       {"exhaustive", options.exhaustive}, {"query_points", result.query_points},
                       {"seconds", {{"prune", result.seconds_prune}, {"fast", result.seconds_fast}, {"rank", result.seconds_rank}, {"total", result.seconds_total}}}, {"ranked", nlohmann::json::array()}};
    for (std::size_t r = 0; r < result.ranked.size(); ++r) {
      const RankedStyle& s = result.ranked[r];
      out["ranked"].push_back({{"rank", r + 1}, {"index", s.index}, {"style_id", s.style_id}, {"source_path", s.source_path}, {"distance", s.distance}, {"mean_distance", s.mean_distance}});
    }
    std::printf("%s\n", out.dump(1).c_str());
  } else {
    std::printf("%zu query points; %zu of %zu styles kept by pruning (%s); %zu ranked exactly (%s), %zu abandoned early; %.3f s (prune %.3f, fast %.3f, exact %.3f)\n",
                result.query_points, result.candidates, result.styles, query.hull ? "X_h" : "query width", result.exact, options.exhaustive ? "exhaustive" : "fast path",
                result.abandoned, result.seconds_total, result.seconds_prune, result.seconds_fast, result.seconds_rank);
    std::printf("%4s  %10s  %12s  %s\n", "rank", "style", "mean (mm)", "source");
    for (std::size_t r = 0; r < result.ranked.size(); ++r) {
      const RankedStyle& s = result.ranked[r];
      std::printf("%4zu  %10llu  %12.3f  %s\n", r + 1, static_cast<unsigned long long>(s.style_id), 1000 * s.mean_distance, s.source_path.c_str());
    }
  }
  return kExitOk;
}

int RunMakeQuery(int argc, char** argv) {
  CLI::App app("Make a video-like query from one style of an index: visible outer strands within an azimuth range, fragmented, noisy, a few flipped; and X_h.",
               argv[0]);
  std::string index_path, database, output, hull_output;
  std::size_t style = 0;
  QueryMakerOptions options;
  app.add_option("--index", index_path, "Index folder")->required();
  app.add_option("--style", style, "Style to imitate: its position in the index (0-based)")->required();
  app.add_option("--database", database, "Database folder holding the style files (default: the one index.json records)");
  app.add_option("-o,--output", output, "Query strands (.data .hair .ply .obj .usda)")->required();
  app.add_option("--hull-output", hull_output, "X_h mesh (.obj .ply .off)");
  app.add_option("--azimuth-min", options.azimuth_min, "Degrees")->capture_default_str();
  app.add_option("--azimuth-max", options.azimuth_max, "Degrees")->capture_default_str();
  app.add_option("--fragments", options.fragments, "Query strands")->capture_default_str();
  app.add_option("--seed", options.seed, "Random seed")->capture_default_str();
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  const HairIndex index(index_path);
  if (style >= index.size()) throw ValueError("make-query: --style " + std::to_string(style) + " is not below the index's " + std::to_string(index.size()) + " styles");
  const std::filesystem::path folder = database.empty() ? std::filesystem::path(index.database()) : std::filesystem::path(database);
  options.sample_spacing = index.sample_spacing();
  const MadeQuery made = MakeVideoLikeQuery(ReadHairModel(folder / index.style(style).source_path), index.ReadRoughMesh(style), options);
  WriteHairModel(made.fragments, output, StrandFormatFromExtension(output));
  if (!hull_output.empty()) WriteTriangleMesh(*made.query.hull, hull_output);
  std::printf("%s: %zu query strands from style %llu (%s), azimuths %.0f to %.0f degrees%s\n", output.c_str(), made.fragments.num_strands(),
              static_cast<unsigned long long>(index.style(style).style_id), index.style(style).source_path.c_str(), options.azimuth_min, options.azimuth_max,
              hull_output.empty() ? "" : ("; X_h " + hull_output).c_str());
  return kExitOk;
}

int RunRender(int argc, char** argv) {
  CLI::App app("Render a hair model on a head along a camera path: frames, an H.264 video and the truth (cameras, masks, depth, 2D orientation).", argv[0]);
  std::string model_path, head_path, path = "selfie", output;
  bool preview = false, no_blur = false;
  SceneOptions options;
  app.add_option("model", model_path, "Hair model (any strand format)")->required();
  app.add_option("--head", head_path, "Head mesh (.obj .ply .off) in the model's frame (default: the procedural head)");
  app.add_option("--path", path, "interview, selfie, turntable, or a cameras.json to follow")->capture_default_str();
  app.add_option("--frames", options.path.frames, "Frames")->capture_default_str();
  app.add_option("--fps", options.path.fps, "Frames per second of the video and of the frame times")->capture_default_str();
  app.add_option("--width", options.path.width, "Pixels")->capture_default_str();
  app.add_option("--height", options.path.height, "Pixels")->capture_default_str();
  app.add_option("--azimuth-min", options.path.azimuth_min, "Degrees (0: the face's direction)")->capture_default_str();
  app.add_option("--azimuth-max", options.path.azimuth_max, "Degrees")->capture_default_str();
  app.add_option("--distance", options.path.distance, "Camera distance from the head centre, metres")->capture_default_str();
  app.add_option("--hair-radius", options.render.hair_radius, "Strand radius, metres")->capture_default_str();
  app.add_option("--root-colour", options.render.root_colour, "Hair albedo at the root (linear RGB)");
  app.add_option("--tip-colour", options.render.tip_colour, "Hair albedo at the tip (linear RGB)");
  app.add_option("--light", options.render.light_direction, "Direction towards the light (x y z)");
  app.add_option("--samples", options.render.samples_per_side, "Antialiasing: n x n samples per pixel")->capture_default_str();
  app.add_option("--noise", options.noise, "Sensor noise, 8-bit levels")->capture_default_str();
  app.add_option("--exposure-jitter", options.exposure_jitter, "Frame-to-frame exposure change, fraction")->capture_default_str();
  app.add_flag("--no-blur", no_blur, "No motion blur");
  app.add_option("--seed", options.path.seed, "Seed of the path's shake, noise and exposure")->capture_default_str();
  app.add_option("--jobs", options.render.jobs, "Worker threads (0: every core)")->capture_default_str();
  std::vector<float> hat_colour;
  bool glasses = false;
  app.add_option("--hat", hat_colour, "A knitted hat over the hair, of this albedo (linear RGB; the procedural head only)")->expected(3);
  app.add_flag("--glasses", glasses, "Round glasses before the eyes (the procedural head only)");
  app.add_flag("--preview", preview, "A quick look at any model: a 24-frame turntable at 320 x 240 (and preview.png, eight views)");
  app.add_option("-o,--output", output, "Scene folder (written as OUTPUT.partial, renamed when complete; a rerun resumes)")->required();
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  const HairModel hair = ReadHairModel(model_path);
  TriangleMesh head;
  if (head_path.empty()) {
    ProceduralHead procedural = BuildProceduralHead(ProceduralHeadOptions());
    // Drawn as the person, never as hair (scenes/wear.h); the scene writes them as truth/wear-*.ply.
    if (!hat_colour.empty()) options.render.wear.push_back(WornHat(procedural, hair, {hat_colour[0], hat_colour[1], hat_colour[2]}));
    if (glasses) options.render.wear.push_back(WornGlasses(procedural));
    head = std::move(procedural.mesh);
    options.render.face_landmarks = std::move(procedural.landmarks);
  } else {
    if (!hat_colour.empty() || glasses) throw ValueError("render: --hat and --glasses fit the procedural head only, not " + head_path);
    head = ReadTriangleMesh(head_path);
  }
  if (no_blur) options.blur_samples = 1;
  if (preview) {
    options.path.kind = CameraPathKind::kTurntable;
    options.path.frames = 24, options.path.width = 320, options.path.height = 240;
    options.blur_samples = 1, options.noise = 0, options.exposure_jitter = 0;
  } else if (path.size() > 5 && path.substr(path.size() - 5) == ".json") {
    options.cameras = ReadCamerasJson(path);
  } else {
    options.path.kind = CameraPathKindFromName(path);
  }
  // A fixed camera filming a turning head: the room stays still in the image.
  options.render.room_follows_camera = !options.cameras && options.path.kind == CameraPathKind::kInterview;
  ProgressBar bar("render");
  const SceneReport report = RenderScene(hair, head, options, output, [&](std::size_t done, std::size_t total) {
    bar.Update(done, total);
    return true;
  });
  bar.Finish();
  if (preview) WriteTurntableSheet(output);
  std::printf("%s: %d frames rendered (%d kept from an earlier run), %.2f s a frame%s\n", output.c_str(), report.frames, report.frames_kept, report.seconds_per_frame,
              report.video_codec.empty() ? "" : ", video.mp4 (H.264)");
  return kExitOk;
}

int RunRenderSet(int argc, char** argv) {
  CLI::App app("Render a fixed scene set (ci: 3 scenes of 40 frames at 320 x 240; benchmark: 12 of 80 at 640 x 480; heads; profile; wear; "
               "phone: 4K at 60 fps and a long clip; train: the hair network's rendered training frames) with its truth.",
               argv[0]);
  std::string set, output, crops;
  app.add_option("set", set, SceneSetNames())->required();
  app.add_option("-o,--output", output, "Folder of the scenes (one folder each, and set.json)")->required();
  app.add_option("--crops", crops,
                 "Also write every frame as the hair network sees it (the square around the head, or the whole frame where the "
                 "head fills it), with its hair mask, into CROPS/images and CROPS/masks (scripts/train-hair-network.py --rendered CROPS)");
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  ProgressBar bar("render-set " + set);
  RenderSceneSet(set, output, [&](std::size_t done, std::size_t total) {
    bar.Update(done, total);
    return true;
  });
  bar.Finish();
  std::printf("%s: scene set %s (%zu scenes)\n", output.c_str(), set.c_str(), SceneSet(set).size());
  if (!crops.empty()) {
    int pairs = 0;
    for (const SceneSpec& scene : SceneSet(set)) pairs += WriteHairTrainingCrops(std::filesystem::path(output) / scene.name, crops, HairSegmentationOptions());
    std::printf("%s: %d training crops (images/, masks/)\n", crops.c_str(), pairs);
  }
  return kExitOk;
}

int RunRun(int argc, char** argv) {
  CLI::App app("Reconstruct the hair from a video: frames, person masks, COLMAP cameras, head frame, visual hull, depth maps (stage A; a rerun "
               "reuses the stages whose inputs did not change), then hair masks, X_h, 2D and 3D strands and, with --index, the best style deformed to the person (stage B).",
               argv[0]);
  std::string video, output, index;
  ReconstructionOptions run_options;
  HeadShapeOptions& options = run_options.head_shape;
  bool no_depth = false, frontal_faces = false;
  app.add_option("video", video, "The video (mp4, avi, mkv, mov; a turn of the head)")->required();
  app.add_option("--index", index, "Hairstyle index to retrieve from (hairindex build)");
  app.add_option("-o,--output", output, "Output folder")->required();
  app.add_option("--fps", options.frames.fps, "Frames per second taken from the video")->capture_default_str();
  app.add_option("--max-frames", options.frames.max_frames, "At most this many frames, spread over the motion the video shows (0: all)")->capture_default_str();
  bool frames_by_time = false;
  app.add_flag("--frames-by-time", frames_by_time, "Spread the frames over the video's time, still stretches included (default: over its motion)");
  app.add_option("--max-width", options.frames.max_width, "Frames wider than this are scaled down to it, pixels (0: full size)")->capture_default_str();
  app.add_option("--features", options.colmap.max_features, "SIFT features per frame for COLMAP")->capture_default_str();
  app.add_option("--peak-threshold", options.colmap.peak_threshold, "SIFT's peak threshold for COLMAP (lower: more, weaker features; COLMAP's own 0.0067)")
      ->capture_default_str();
  app.add_option("--overlap", options.colmap.sequential_overlap, "COLMAP sequential matching: frames matched after each")->capture_default_str();
  app.add_option("--colmap", options.colmap.binary, "The colmap binary")->capture_default_str();
  app.add_option("--feature-margin", options.feature_margin, "COLMAP's features at least this many face heights inside the person's outline")->capture_default_str();
  bool fast = false;
  app.add_flag("--fast", fast, "COLMAP on every core with its own matcher: feature extraction in parallel, but two runs of one video give different cameras and hair");
  app.add_option("--seed", options.colmap.random_seed, "COLMAP's random seed")->capture_default_str();
  app.add_option("--focal", options.colmap.focal_length, "The frames' focal length in pixels, when known (held fixed; 0: estimated)")->capture_default_str();
  app.add_option("--focal-refit", options.colmap.focal_refit.trusted_fraction,
                 "The estimated focal length fitted again on this fraction of COLMAP's sparse points, those that fit best (0: COLMAP's own)")
      ->capture_default_str();
  app.add_option("--min-hull-coverage", options.min_hull_coverage,
                 "Where the hull's silhouettes cover less of the person masks and the triangulated head lay off them, COLMAP's mapper runs again with a stricter filter and the better cameras are kept (0: never; 1: always)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--wide-retry-below", options.wide_retry_below,
                 "Where COLMAP registers fewer than this fraction of the frames, it runs again with wide-baseline features and the loop closed, and the cameras that register more are kept (0: never; 1: always)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--landmark-model", options.faces.landmark_model, "dlib's 68-point shape predictor")->capture_default_str();
  app.add_option("--mask-network", options.masks.network, "A person segmentation network (ONNX or Caffe) instead of the graph cut");
  app.add_option("--voxel", options.hull.voxel_size, "Visual hull voxel size, metres")->capture_default_str();
  app.add_option("--depth-band", options.depth.band, "Depth maps: search band behind the hull, metres (0: the hull's depth)")->capture_default_str();
  app.add_flag("--no-depth", no_depth, "Skip the depth maps");
  bool level_by_plane = false;
  app.add_flag("--level-by-plane", level_by_plane, "Level the head frame with the plane of the camera centres (before issue 21), not the cameras' x axes");
  std::string head_frame_source;
  app.add_option("--head-frame", head_frame_source,
                 "Where the head frame comes from: landmarks (triangulated), few (the generic head fitted to the frames' landmarks) or silhouette "
                 "(the cameras' aim and the person's outline); default: the surest that succeeds")
      ->check(CLI::IsMember({"landmarks", "few", "silhouette"}));
  bool keep_loose_fit = false;
  app.add_flag("--keep-loose-landmarks", keep_loose_fit,
               "Keep the triangulated landmarks' head frame even where they fit the generic head loosely (default: found another way, with a warning)");
  bool no_refine_head_frame = false;
  app.add_flag("--no-refine-head-frame", no_refine_head_frame,
               "Keep the triangulated landmarks' similarity as the head frame (default: refitted by the reprojection of the generic head's landmarks onto the "
               "detections the triangulation kept)");
  app.add_flag("--faces-required", frontal_faces,
               "Stop with an error when the face is seen too little to triangulate its landmarks (default: a head frame from a few frames' landmarks, "
               "or from the cameras and the silhouette, with a warning)");
  Strands2dStageOptions& images_options = run_options.strands_2d;
  HairStrandsOptions& hair_options = run_options.hair_strands;
  app.add_option("--database", hair_options.database, "Database folder of the index's style files (default: the one the index records)");
  app.add_option("--hair-network", images_options.segmentation.network, "Hair segmentation network (ONNX or Caffe; default: the project's, hair_network/)")
      ->capture_default_str();
  bool graph_cut = false;
  app.add_flag("--graph-cut", graph_cut, "Hair masks by the seeded graph cut instead of a network");
  bool no_refine = false;
  app.add_flag("--no-refine", no_refine, "The network's probability as it is (no GrabCut redrawing its edge)");
  app.add_option("--person-margin", images_options.segmentation.person_margin,
                 "The network's hair is cut to the person mask grown by this many pixels per 640 of width (negative: not cut)")
      ->capture_default_str();
  bool no_hair_seeds = false;
  app.add_flag("--no-hair-seeds", no_hair_seeds, "The person masks' first cut seeded by the face alone (not also by the hair network's sure hair)");
  bool plain_person_cut = false;
  app.add_flag("--plain-person-cut", plain_person_cut,
               "Cut the network's hair to the person mask alone (by default hair outside it is kept where it joins the hair inside and has its colour)");
  app.add_option("--hair-class", images_options.segmentation.hair_class, "The network's hair channel")->capture_default_str();
  app.add_option("--query-strands", hair_options.query.target_strands, "About this many 3D query strands")->capture_default_str();
  app.add_option("-k,--top-k", hair_options.retrieval.retrieval.top_k, "Styles ranked")->capture_default_str();
  bool no_prune = false;
  app.add_flag("--no-prune", no_prune, "Retrieval: rank every style of the index, however large (no pruning by X_h's or the query strands' size)");
  app.add_option("--rank-every-style-up-to", hair_options.retrieval.rank_every_style_up_to,
                 "Retrieval: an index of at most this many styles is ranked whole, a larger one pruned by X_h's size (0: always pruned, the paper)")
      ->capture_default_str();
  app.add_option("--point-cap", hair_options.retrieval.retrieval.point_cap, "Retrieval: the most one query point counts in Eq. 1, metres")->capture_default_str();
  app.add_option("--align-rounds", hair_options.retrieval.retrieval.align_rounds, "Retrieval: move the query onto each candidate first (rounds; 0: trust the head frame)")->capture_default_str();
  app.add_option("--direction-votes", hair_options.retrieval.direction_votes, "Best styles that vote on the query strands' directions (0: none)")->capture_default_str();
  bool no_deform = false;
  app.add_flag("--no-deform", no_deform, "Write the retrieved style as it is (no deformation towards X_h, no re-ranking)");
  app.add_option("--deform-styles", hair_options.deformation.styles, "Retrieved styles deformed and ranked again")->capture_default_str();
  app.add_option("--deform-smoothness", hair_options.deformation.registration.smoothness, "Registration: smoothness weight per level, coarse to fine")
      ->delimiter(',')->capture_default_str();
  app.add_option("--deform-reverse", hair_options.deformation.registration.reverse_weight, "Registration: weight of X_h's vertices pulling M_i' (0: none)")->capture_default_str();
  app.add_option("--deform-offset", hair_options.deformation.max_offset,
                 "Registration: M_i' kept as far out from X_h as M_i lies from its strands, at most this (metres; 0: on X_h, as the paper)")->capture_default_str();
  app.add_option("--head-clearance", hair_options.deformation.head_clearance,
                 "Push deformed strand points out of the generic head to this far above it (metres; negative: not)")->capture_default_str();
  bool rerank = false;
  app.add_flag("--rerank", rerank, "Rank the deformed styles again by Eq. 1 and take the best (the paper); default: retrieval's best, deformed");
  bool no_colour = false;
  app.add_flag("--no-colour", no_colour, "Keep the style's own colours (no hair colour from the frames)");
  bool paper_reranking = false;
  app.add_flag("--deformed-only", paper_reranking, "Styles go on deformed even where undeformed was closer to the query strands (the paper)");
  bool deform_by_distance = false;
  app.add_flag("--deform-by-distance", deform_by_distance,
               "Choose between the output style deformed and as retrieved by Eq. 1 against the query strands; default: by the hair masks");
  app.add_option("--judged-styles", hair_options.deformation.judged_styles,
                 "How many of the deformed styles (best ranked first) the hair masks judge for the output (1: only retrieval's best)")
      ->capture_default_str();
  app.add_option("--judge-margin", hair_options.deformation.switch_standard_errors,
                 "Another style replaces retrieval's best only where the hair masks prefer it by more than this many standard errors (0: by any margin)")
      ->capture_default_str();
  bool masks_alone = false;
  app.add_flag("--masks-alone", masks_alone,
               "The hair masks alone choose among the styles (default: checked, and overruled where another style's strands follow the frames' orientation maps much better)");
  app.add_flag("--deform-steps", hair_options.write_steps, "Also write retrieval's best style after each deformation step (steps/)");
  bool no_trim = false;
  app.add_flag("--no-trim", no_trim, "Regrowth: keep the strands' tips that the frames see off the person (default: cut)");
  app.add_option("--trim-vote", hair_options.trim.off_fraction,
                 "Regrowth: a strand's tip is cut where at least this fraction of the judged frames that see it put it off the person")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
  bool no_bare_head_trim = false;
  app.add_flag("--no-bare-head-trim", no_bare_head_trim,
               "Regrowth: cut the tips off the person only, not those over a face or ear the hair masks see bare (default: both)");
  app.add_option("--orientation-lead", hair_options.deformation.orientation_lead,
                 "Deformation: a style whose strands follow the orientation maps better than the masks' choice's by this much goes on instead (0: the masks choose)")
      ->check(CLI::Range(0.0, 2.0))
      ->capture_default_str();
  app.add_flag("--measure-judged-styles", hair_options.deformation.measure_judged_styles,
               "Deformation: finish every judged style and record its agreements (with --deform-steps, steps/judged-RR.hair), for the measures; the choice is the same");
  bool no_hat_check = false;
  app.add_flag("--no-hat-check", no_hat_check, "Do not look for a hat over the crown (default: what covers the crown counts as unseen hair)");
  bool no_regrow = false;
  app.add_flag("--no-regrow", no_regrow, "No local deformation: the deformed strands are the output (not regrown from the scalp)");
  app.add_option("--field-resolution", hair_options.field.resolution, "Local deformation: voxels of the orientation field along the hair's longest side")
      ->capture_default_str();
  app.add_option("--field-dilation", hair_options.field.volume_dilation, "Local deformation: the hair volume, the strands' voxels dilated by this many voxels")
      ->capture_default_str();
  app.add_option("--query-weight", hair_options.field.query_weight, "Local deformation: weight w2 of the query strands in the orientation field")->capture_default_str();
  app.add_option("--guide-pull", hair_options.regrowth.guide_pull, "Regrowth: each step's pull back to the deformed strand regrown (0: the field alone, as the paper)")
      ->capture_default_str();
  app.add_option("--guide-merge", hair_options.regrowth.guide_merge_length, "Regrowth: a scalp root's gap to its guide closes over this arc length (metres)")
      ->capture_default_str();
  app.add_option("--strand-vertices", hair_options.regrowth.vertices, "Regrowth: vertices per regrown strand")->capture_default_str();
  bool colmap_defaults = false;
  app.add_flag("--colmap-defaults", colmap_defaults, "COLMAP's own defaults for features, matching and mapping (the benchmarks' baseline)");
  bool no_head_fit = false;
  app.add_flag("--no-head-fit", no_head_fit, "No part C: the generic head, not one fitted to the face, is written under the hair");
  app.add_option("--yaw-search", run_options.face.yaw_search_degrees,
                 "Part C: where the face's direction is unsure (few frames' landmarks, or none), fit the head from turns within this many degrees and keep the one closest to the skin (0: one start)")
      ->check(CLI::Range(0.0, 90.0))
      ->capture_default_str();
  bool no_skin_fit = false, skin_keeps_rotation = false, skin_refits_tilt = false;
  app.add_flag("--skin-refits-tilt", skin_refits_tilt, "Part C: the skin refits the head's tilt and roll too where stage A levelled them with the cameras' arc");
  app.add_flag("--no-skin-fit", no_skin_fit, "Part C: fit the head to the landmarks alone, not to the skin the depth maps see as well");
  app.add_flag("--skin-keeps-rotation", skin_keeps_rotation, "Part C: the skin refits the head's scale, position and face, not its rotation");
  bool stage_a_frame = false;
  app.add_flag("--stage-a-frame", stage_a_frame, "Part D in stage A's head frame, not the one the fitted head refines");
  bool no_report = false, no_index = false;
  app.add_flag("--no-report", no_report, "No report.html (hairrecon report OUT writes it later)");
  app.add_flag("--no-index", no_index, "Without --index, no retrieval (the hair masks and strands only) instead of the default index");
  DefaultIndexOptions& default_index = run_options.default_index_options;
  app.add_option("--default-styles", default_index.styles,
                 "Styles of the default procedural index, made once in " + default_index.cache.string() + " ($HAIR_CACHE_DIR) when --index is not given")
      ->capture_default_str();
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  run_options.report = !no_report;
  run_options.default_index = !no_index;
  run_options.face.enabled = !no_head_fit;
  run_options.face.refine_head_frame = !stage_a_frame;
  if (no_skin_fit) run_options.face.fit.skin.enabled = false;
  if (skin_keeps_rotation) run_options.face.fit.skin.refit_rotation = false;
  if (skin_refits_tilt) run_options.face.keep_levelled_up = false;
  options.depth_maps = !no_depth;
  options.alignment.few_faces = !frontal_faces;
  if (!head_frame_source.empty()) options.alignment.source = ParseHeadFrameSource(head_frame_source);
  options.alignment.replace_loose_fit = !keep_loose_fit;
  if (no_refine_head_frame) options.alignment.refine_by_reprojection = false;
  options.frames.spread_by_motion = !frames_by_time;
  if (level_by_plane) options.alignment.level_by_camera_axes = false;
  options.masks.seed_without_face = !frontal_faces;
  if (graph_cut) images_options.segmentation.network.clear();
  if (no_refine) images_options.segmentation.refine_by_cut = false;
  // The person masks' sure hair comes from the same network as the hair masks (none with --graph-cut).
  options.masks.hair_network = no_hair_seeds ? std::string() : images_options.segmentation.network;
  options.masks.hair_input = images_options.segmentation.network_input;
  options.masks.hair_class = images_options.segmentation.hair_class;
  if (plain_person_cut) images_options.segmentation.keep_hair_coloured_outside_person = false;
  images_options.crown_cover.enabled = !no_hat_check;
  options.colmap.reproducible = !fast;
  if (no_prune) hair_options.retrieval.retrieval.prune = false;
  hair_options.deformation.enabled = !no_deform;
  hair_options.deformation.keep_undeformed = !paper_reranking;
  hair_options.deformation.choose_by_hair_masks = !deform_by_distance;
  hair_options.deformation.check_orientation = !masks_alone;
  if (masks_alone) hair_options.deformation.orientation_lead = 0;
  hair_options.colour = !no_colour;
  hair_options.regrow = !no_regrow;
  hair_options.trim.enabled = !no_trim;
  hair_options.trim.bare_head_is_off = !no_bare_head_trim;
  hair_options.deformation.rerank = rerank;
  hair_options.deformation.offset_by_strands = hair_options.deformation.max_offset > 0;
  if (colmap_defaults) {
    options.colmap.max_features = 8192, options.colmap.sequential_overlap = 10, options.colmap.max_image_size = 3200;
    options.colmap.peak_threshold = 0.0067, options.colmap.init_min_inliers = 100, options.colmap.init_min_tri_angle = 16;
  }
  run_options.index = index;
  std::unique_ptr<ProgressBar> bar;
  StageCallbacks callbacks;
  callbacks.stage = [&](const std::string& stage) {
    if (bar) bar->Finish();
    bar = std::make_unique<ProgressBar>(stage);
  };
  callbacks.progress = [&](std::size_t done, std::size_t total) {
    if (bar) bar->Update(done, total);
    return true;
  };
  const ReconstructionResult run = RunReconstruction(video, output, run_options, callbacks);
  if (bar) bar->Finish();
  bar.reset();
  const HeadShapeResult& result = run.head_shape;
  for (const std::string& w : run.head_shape_warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  double total = 0;
  for (const StageRecord& s : run.head_shape_stages) {
    std::printf("  %-13s %7.1f s%s\n", s.name.c_str(), s.seconds, s.reused ? " (reused)" : "");
    total += s.seconds;
  }
  std::printf("%s: %zu of %zu frames registered, views span %.0f degrees, hull %zu vertices, %.1f s\n", output.c_str(), result.alignment.cameras.frames.size(),
              result.images.size(), result.coverage_degrees, result.hull.mesh.num_vertices(), total);
  auto print_report = [&] {
    if (run.report)
      std::printf("%s: open %s in a browser (%s%.1f MB, %.1f s)\n", output.c_str(), run.report->html.c_str(), run.report->viewer ? "with a 3D view, " : "",
                  double(run.report->bytes) / 1e6, run.report->seconds);
  };
  if (!run.hair_strands) {
    std::printf("(stage B, the hair, needs the depth maps: run without --no-depth)\n");
    print_report();
    return kExitOk;
  }
  const Strands2dResult& images = *run.strands_2d;
  const HairStrandsResult& hair = *run.hair_strands;
  for (const std::string& w : run.hair_warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  for (const StageRecord& s : run.hair_stages) {
    std::printf("  %-13s %7.1f s\n", s.name.c_str(), s.seconds);
    total += s.seconds;
  }
  std::size_t used = std::size_t(std::count(images.used.begin(), images.used.end(), 1)), traced = 0;
  for (const auto& t : images.traced) traced += t.size();
  std::printf("%s: hair in %zu frames, X_h %zu faces, %zu 2D strands in %zu frames, %zu query strands", output.c_str(), used, hair.hair_hull.num_faces(), traced,
              images.strand_cameras.size(), hair.query.num_strands());
  if (hair.retrieval) {
    const RetrievalResult& retrieval = hair.retrieval->retrieval;
    std::printf(", best style %llu (%s) of %zu, mean distance %.1f mm", static_cast<unsigned long long>(retrieval.ranked[0].style_id),
                retrieval.ranked[0].source_path.c_str(), retrieval.styles, retrieval.ranked[0].mean_distance * 1000);
    if (hair.deformation) {
      const DeformedStyle& best = hair.deformation->styles[0];
      const std::string how = best.deformed ? "deformed" : "undeformed (the " + hair.deformation->chosen_by + " preferred it)";
      std::printf("; output style %llu (retrieval's %zu.), %s, mean distance %.1f mm", static_cast<unsigned long long>(best.style_id),
                  best.retrieval_rank, how.c_str(), best.distance_ranked * 1000);
      if (hair.field) std::printf("; %zu strands regrown from the scalp", hair.best.num_strands());
    }
  } else {
    std::printf(" (--no-index: no retrieval)");
  }
  std::printf("; %.1f s in all\n", total);
  if (run.face.fit) {
    const HeadFit& f = *run.face.fit;
    char skin[128] = "";
    if (f.skin_points > 0) std::snprintf(skin, sizeof skin, " and %zu patches of skin in the depth maps (%.1f mm RMS)", f.skin_points, f.skin_rms_displaced * 1000);
    std::printf("%s: the head fitted to %zu landmarks (%.1f mm RMS, the generic head %.1f mm)%s, textured from %zu frames (%.0f%% of it seen): head.obj, head.ply\n",
                output.c_str(), f.landmarks_used, f.rms_fitted * 1000, f.rms_generic * 1000, skin, run.face.texture ? run.face.texture->frames_used : 0,
                run.face.texture ? 100 * run.face.texture->seen_fraction : 0.0);
  }
  if (index.empty() && !run.index.empty())
    std::printf("%s: styles from the default procedural index %s%s (--index for your own)\n", output.c_str(), run.index.c_str(),
                run.default_index_made ? ", made by this run and kept for the next" : "");
  print_report();
  return kExitOk;
}

int RunReport(int argc, char** argv) {
  CLI::App app("Write RUN/report.html again from a run folder's files: the frames beside the output drawn from the same cameras, masks, "
               "strands, the top styles, a 3D viewer, times and parameters.", argv[0]);
  std::string run;
  RunReportOptions options;
  std::string three_js = options.three_js.string();
  app.add_option("run", run, "The output folder of hairrecon run")->required();
  app.add_option("--frames", options.frames, "Registered frames shown beside the output")->capture_default_str();
  app.add_option("--frame-width", options.frame_width, "Width of the frames on the page, pixels")->capture_default_str();
  app.add_option("--styles", options.styles, "Top styles shown with thumbnails")->capture_default_str();
  app.add_option("--viewer-strands", options.viewer_strands, "At most this many output strands in the 3D viewer")->capture_default_str();
  app.add_option("--three-js", three_js, "three.js's three.min.js (UMD build)")->capture_default_str();
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  options.three_js = three_js;
  ProgressBar bar("report");
  const RunReportResult result = WriteRunReport(run, options, [&](std::size_t done, std::size_t total) {
    bar.Update(done, total);
    return true;
  });
  bar.Finish();
  for (const std::string& note : result.notes) std::printf("note: %s\n", note.c_str());
  std::printf("%s: %zu frames, %zu styles, %s; %.1f MB, %.1f s\n", result.html.c_str(), result.frames, result.styles,
              result.viewer ? "a 3D view" : "no 3D view", double(result.bytes) / 1e6, result.seconds);
  return kExitOk;
}

int RunSegment(int argc, char** argv) {
  CLI::App app("Hair masks for photos or a video's frames on their own: probability, mask and overlay per image, and segment.json.", argv[0]);
  std::string input, output;
  SegmentImagesOptions options;
  bool graph_cut = false, json = false, no_overlay = false;
  app.add_option("input", input, "A photo (jpg, png, bmp, tif, webp), a folder of photos, or a video (mp4, avi, mkv, mov, webm)")->required();
  app.add_option("-o,--output", output, "Output folder")->required();
  app.add_option("--hair-network", options.segmentation.network, "Hair segmentation network (ONNX or Caffe)")->capture_default_str();
  app.add_option("--hair-class", options.segmentation.hair_class, "The network's hair channel (networks with several)")->capture_default_str();
  app.add_option("--network-input", options.segmentation.network_input, "The network's input, pixels (square)")->capture_default_str();
  app.add_option("--head-crop", options.segmentation.head_crop, "Crop around a small head: half side in head radii (0: the whole image)")->capture_default_str();
  app.add_flag("--graph-cut", graph_cut, "The seeded graph cut instead of a network");
  bool no_refine = false;
  app.add_flag("--no-refine", no_refine, "The network's probability as it is (no GrabCut redrawing its edge)");
  app.add_option("--fps", options.frames.fps, "A video's frames per second segmented")->capture_default_str();
  app.add_option("--max-frames", options.frames.max_frames, "At most this many of a video's frames (0: all)")->capture_default_str();
  app.add_flag("--no-overlay", no_overlay, "No overlay pictures");
  app.add_flag("--json", json, "Print segment.json's numbers instead of a summary");
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  if (graph_cut) options.segmentation.network.clear();
  if (no_refine) options.segmentation.refine_by_cut = false;
  options.overlay = !no_overlay;
  ProgressBar bar("segment");
  const SegmentImagesResult result = SegmentImages(input, output, options, [&](std::size_t done, std::size_t total) {
    bar.Update(done, total);
    return true;
  });
  bar.Finish();
  if (json) {
    const std::vector<std::uint8_t> bytes = ReadFileBytes(std::filesystem::path(output) / "segment.json");
    std::fwrite(bytes.data(), 1, bytes.size(), stdout);
    return kExitOk;
  }
  double hair = 0, seconds = 0;
  std::size_t faces = 0;
  for (const SegmentedImage& s : result.images) hair += s.hair_fraction, seconds += s.seconds, faces += s.face;
  std::printf("%s: %zu images segmented (%s), a face in %zu, hair %.1f%% of the pixels on average, %.3f s per image; %.1f s in all\n", output.c_str(),
              result.images.size(), result.method.c_str(), faces, 100 * hair / double(result.images.size()), seconds / double(result.images.size()),
              result.seconds);
  return kExitOk;
}

std::span<const Command> HairreconCommands() {
  static const Command commands[] = {
      {"cameras", "Check a cameras.json; print intrinsics, azimuth span and distances", &RunCameras},
      {"query", "Rank an index's styles by the strand distance (Eq. 1) to query strands", &RunQuery},
      {"make-query", "Make a video-like query (and X_h) from a style of an index, for tests and benchmarks", &RunMakeQuery},
      {"render", "Render a hair model along a camera path, with the truth (masks, depth, orientation, cameras); --preview for a turntable", &RunRender},
      {"run", "Reconstruct the hair from a video: cameras, hull, depth (stage A); hair masks, strands, retrieval, hair files (stage B)", &RunRun},
      {"report", "Write a run folder's report.html again (frames beside the output, masks, strands, styles, a 3D viewer)", &RunReport},
      {"segment", "Hair masks for photos, a folder of photos or a video's frames (the project's network by default)", &RunSegment},
      {"render-set", "Render a fixed scene set that the benchmarks and end-to-end tests use", &RunRenderSet},
  };
  return commands;
}

}  // namespace hair

#include "scenes/scene_set.h"

#include <nlohmann/json.hpp>

#include <cmath>

#include "base/errors.h"
#include "base/file_io.h"
#include "base/json_file.h"
#include "formats/example_model.h"
#include "scenes/wear.h"
#include "synth/hairstyle_generator.h"
#include "synth/procedural_head.h"

namespace hair {

SceneOptions SceneSpec::Options() const {
  SceneOptions options;
  options.path.kind = path;
  options.path.frames = frames;
  options.path.width = width, options.path.height = height;
  options.path.azimuth_min = view_centre - view_range / 2, options.path.azimuth_max = view_centre + view_range / 2;
  options.path.pitch = pitch;
  options.path.seed = style_index + 1;
  options.render.root_colour = root_colour, options.render.tip_colour = tip_colour;
  options.render.light_direction = light;
  options.render.room_follows_camera = path == CameraPathKind::kInterview;
  options.path.fps = fps;
  if (!blur) options.blur_samples = 1;
  options.video_width = video_width, options.video_height = video_height;
  options.still_seconds = still_seconds;
  return options;
}

std::string SceneSetNames() { return "ci, benchmark, heads, profile, wear, phone, train"; }

std::vector<SceneSpec> SceneSet(const std::string& name) {
  const std::array<float, 3> black_root{0.02f, 0.015f, 0.012f}, black_tip{0.05f, 0.04f, 0.03f};
  const std::array<float, 3> brown_root{0.09f, 0.055f, 0.03f}, brown_tip{0.30f, 0.20f, 0.10f};
  const std::array<float, 3> blond_root{0.35f, 0.25f, 0.12f}, blond_tip{0.75f, 0.60f, 0.35f};
  const std::array<float, 3> red_root{0.25f, 0.07f, 0.03f}, red_tip{0.45f, 0.15f, 0.06f};
  using K = CameraPathKind;
  if (name == "ci") {
    // Style indices: categories cycle buzz, crop, bob, shoulder, long, waist, ponytail, bun.
    return {{"ci-bob-selfie", 2, K::kSelfie, 40, 320, 240, 120, brown_root, brown_tip, {0.35, 0.75, 0.55}, 10'000, 24, HeadShape()},
            {"ci-long-interview", 4, K::kInterview, 40, 320, 240, 150, black_root, black_tip, {-0.4, 0.7, 0.6}, 10'000, 24, HeadShape()},
            {"ci-ponytail-selfie", 6, K::kSelfie, 40, 320, 240, 90, blond_root, blond_tip, {0.5, 0.8, 0.3}, 10'000, 24, HeadShape()}};
  }
  if (name == "benchmark") {
    std::vector<SceneSpec> set;
    const std::array<float, 3>* roots[4] = {&brown_root, &black_root, &blond_root, &red_root};
    const std::array<float, 3>* tips[4] = {&brown_tip, &black_tip, &blond_tip, &red_tip};
    const double ranges[3] = {90, 120, 150};
    const std::array<double, 3> lights[3] = {{0.35, 0.75, 0.55}, {-0.5, 0.7, 0.5}, {0.1, 0.9, 0.4}};
    for (std::uint64_t i = 0; i < 12; ++i) {
      SceneSpec s;
      s.style_index = i;  // Twelve styles: every category, and four again with other textures.
      s.path = i % 2 == 0 ? K::kSelfie : K::kInterview;
      s.frames = 80, s.width = 640, s.height = 480;
      s.view_range = ranges[i % 3];
      s.root_colour = *roots[i % 4], s.tip_colour = *tips[i % 4];
      s.light = lights[(i / 3) % 3];
      s.name = "bench-" + std::to_string(i) + "-" + DefaultDatabaseStyle(1, i).category + "-" + CameraPathKindName(s.path);
      set.push_back(s);
    }
    return set;
  }
  if (name == "heads") {
    // Heads other than the generic one, each by a different factor or two (5 to 12%, about one
    // to two standard deviations of adult heads), with short styles (buzz, crop) that leave the
    // face and most of the head's outline in view; 48 selfie frames at 480 x 360.
    std::vector<SceneSpec> set;
    const HeadShape shapes[4] = {{1.10, 0.93, 1.0, 1.0, 1.10, 1.0, 1.0}, {0.92, 1.0, 1.08, 1.10, 1.0, 1.10, 1.0},
                                 {0.95, 1.08, 1.0, 1.0, 0.92, 0.92, 1.10}, {1.05, 1.0, 0.93, 0.92, 1.05, 1.0, 1.0}};
    const char* names[4] = {"heads-0-wide-short", "heads-1-narrow-deep", "heads-2-tall-narrow-jaw", "heads-3-shallow"};
    for (std::uint64_t i = 0; i < 4; ++i) {
      SceneSpec s;
      s.name = names[i];
      s.style_index = i % 2 == 0 ? 0 : 9;  // A buzz cut and a crop.
      s.path = K::kSelfie;
      s.frames = 48, s.width = 480, s.height = 360;
      s.view_range = 120;
      s.root_colour = i % 2 == 0 ? black_root : brown_root, s.tip_colour = i % 2 == 0 ? black_tip : brown_tip;
      s.head_shape = shapes[i];
      set.push_back(s);
    }
    return set;
  }
  if (name == "profile") {
    // Videos that show the face little or not at all, 48 frames at 480 x 360. dlib's frontal
    // detector finds the rendered face up to about 25 degrees of yaw, so the first two scenes
    // have a face in a few frames only and the last two in none.
    struct Case {
      const char* name;
      std::uint64_t style;
      K path;
      double centre, range, pitch;
    };
    const Case cases[4] = {{"profile-0-three-quarter-selfie", 9, K::kSelfie, 55, 90, 5},  // 10 to 100 degrees: to past profile.
                           {"profile-1-turn-nod-interview", 1, K::kInterview, 60, 100, 15},  // A fixed camera; the head turns and looks up and down.
                           {"profile-2-back-selfie", 3, K::kSelfie, 180, 120, 5},          // The back of the head only.
                           {"profile-3-side-selfie", 8, K::kSelfie, -70, 80, 10}};         // The right side, the face never in view.
    std::vector<SceneSpec> set;
    for (std::size_t i = 0; i < 4; ++i) {
      SceneSpec s;
      s.name = cases[i].name;
      s.style_index = cases[i].style;
      s.path = cases[i].path;
      s.frames = 48, s.width = 480, s.height = 360;
      s.view_centre = cases[i].centre, s.view_range = cases[i].range, s.pitch = cases[i].pitch;
      s.root_colour = i % 2 == 0 ? brown_root : black_root, s.tip_colour = i % 2 == 0 ? brown_tip : black_tip;
      if (cases[i].centre > 90) s.light = {0.3, 0.75, -0.6};  // Lit from where the camera is.
      set.push_back(s);
    }
    return set;
  }
  if (name == "wear") {
    // A person in a hat, glasses or both: the hat hides the top of the hair, which the masks must
    // not take for hair (the truth's hair masks leave it out); glasses cross the face's landmarks.
    // wear-3 is the hardest hat: near-black over black hair. wear-4 is wear-2 without the glasses,
    // everything else the same, to tell what the glasses do.
    struct Case {
      const char* name;
      std::uint64_t style;
      K path;
      bool hat, glasses;
      std::array<float, 3> hat_colour, root, tip;
    };
    const Case cases[5] = {{"wear-0-crop-hat-selfie", 1, K::kSelfie, true, false, {0.10f, 0.13f, 0.32f}, brown_root, brown_tip},
                           {"wear-1-shoulder-hat-interview", 3, K::kInterview, true, false, {0.30f, 0.05f, 0.05f}, black_root, black_tip},
                           {"wear-2-bob-glasses-selfie", 2, K::kSelfie, false, true, {}, blond_root, blond_tip},
                           {"wear-3-long-hat-glasses-interview", 4, K::kInterview, true, true, {0.025f, 0.025f, 0.03f}, black_root, black_tip},
                           {"wear-4-bob-selfie", 2, K::kSelfie, false, false, {}, blond_root, blond_tip}};
    std::vector<SceneSpec> set;
    for (const Case& c : cases) {
      SceneSpec s;
      s.name = c.name;
      s.style_index = c.style;
      s.path = c.path;
      s.frames = 48, s.width = 480, s.height = 360;
      s.view_range = 120;
      s.root_colour = c.root, s.tip_colour = c.tip;
      s.hat = c.hat, s.glasses = c.glasses, s.hat_colour = c.hat_colour;
      set.push_back(s);
    }
    return set;
  }
  if (name == "phone") {
    // Phone footage (issue 21): a bob (dlib finds its face in few frames), selfie paths from -75
    // to 75 degrees. phone-0 is 20 s at 60 fps in 4K (rendered at 640 x 360 and scaled up; no
    // motion blur at a phone's short shutter); phone-1 films the head for 20 s at 30 fps and then
    // goes on for 100 s with nothing moving, so frames sampled by time would mostly be still.
    std::vector<SceneSpec> set(2);
    for (SceneSpec& s : set) {
      s.style_index = 2;
      s.path = K::kSelfie;
      s.width = 640, s.height = 360;
      s.view_range = 150;
      s.root_colour = brown_root, s.tip_colour = brown_tip;
      s.blur = false;
    }
    set[0].name = "phone-0-bob-4k-60fps-selfie";
    set[0].frames = 1200, set[0].fps = 60;
    set[0].video_width = 3840, set[0].video_height = 2160;
    set[1].name = "phone-1-bob-long-still-selfie";
    set[1].frames = 600, set[1].fps = 30;
    set[1].still_seconds = 100;
    set[1].root_colour = black_root, set[1].tip_colour = black_tip;
    return set;
  }
  if (name == "train") {
    // Training frames for the hair network (issue 17): styles the other sets never use (1000 on),
    // hair colours drawn between black and blond or red, lights, paths, pitches, any side of the
    // head (the photos show few backs), three head shapes in blocks of ten; 12 frames at 640 x 480.
    // Every 5th scene by name is the training program's validation.
    std::vector<SceneSpec> set;
    const HeadShape shapes[3] = {HeadShape(), {1.06, 0.96, 1.0, 1.0, 1.05, 1.0, 1.0}, {0.94, 1.04, 1.05, 1.05, 0.95, 1.05, 1.0}};
    for (std::uint64_t i = 0; i < 30; ++i) {
      SplitMix64 random(0x7261696eull + i);  // "rain": the train set's own stream.
      SceneSpec s;
      s.style_index = 1000 + i;
      s.path = random.Uniform() < 0.5 ? K::kSelfie : K::kInterview;
      s.frames = 12, s.width = 640, s.height = 480;
      s.view_centre = random.Uniform(-180, 180), s.view_range = random.Uniform(90, 240);
      s.pitch = random.Uniform(0, 15);
      const std::array<float, 3>* roots[4] = {&black_root, &brown_root, &blond_root, &red_root};
      const std::array<float, 3>* tips[4] = {&black_tip, &brown_tip, &blond_tip, &red_tip};
      const int a = int(random.Uniform() * 4), b = int(random.Uniform() * 4);
      const float t = float(random.Uniform());
      for (int c = 0; c < 3; ++c) {
        s.root_colour[c] = (1 - t) * (*roots[a])[c] + t * (*roots[b])[c];
        s.tip_colour[c] = (1 - t) * (*tips[a])[c] + t * (*tips[b])[c];
      }
      const double light_azimuth = random.Uniform(-M_PI, M_PI), light_up = random.Uniform(0.4, 0.9);
      const double across = std::sqrt(1 - light_up * light_up);
      s.light = {across * std::sin(light_azimuth), light_up, across * std::cos(light_azimuth)};
      s.head_shape = shapes[i / 10];
      s.name = "train-" + std::to_string(i) + "-" + DefaultDatabaseStyle(1, s.style_index).category + "-" + CameraPathKindName(s.path);
      set.push_back(s);
    }
    return set;
  }
  throw ValueError("scene set \"" + name + "\": expected one of " + SceneSetNames());
}

void RenderSceneSet(const std::string& name, const std::filesystem::path& output, const ProgressCallback& progress) {
  const std::vector<SceneSpec> set = SceneSet(name);
  std::filesystem::create_directories(output);
  nlohmann::json listing{{"format", "hair-toolkit scene set"}, {"version", 1}, {"set", name}, {"scenes", nlohmann::json::array()}};
  ProceduralHead head;
  int head_roots = -1;
  HeadShape head_shape;
  // Progress counts frames, so a set of long scenes shows it within each scene.
  std::size_t total = 0, done = 0;
  for (const SceneSpec& s : set) total += std::size_t(s.frames);
  for (std::size_t i = 0; i < set.size(); ++i) {
    const SceneSpec& s = set[i];
    const HairstyleParameters style = DefaultDatabaseStyle(1, s.style_index);
    listing["scenes"].push_back({{"name", s.name}, {"style_index", s.style_index}, {"category", style.category}, {"path", CameraPathKindName(s.path)},
                                 {"frames", s.frames}, {"width", s.width}, {"height", s.height}, {"view_range", s.view_range}, {"view_centre", s.view_centre}, {"strands", s.strands}, {"hat", s.hat}, {"glasses", s.glasses}, {"fps", s.fps},
                                 {"video_width", s.video_width}, {"video_height", s.video_height}, {"still_seconds", s.still_seconds}});
    if (!std::filesystem::exists(output / s.name / "scene.json")) {
      const auto same_shape = [](const HeadShape& a, const HeadShape& b) {
        return a.width == b.width && a.height == b.height && a.depth == b.depth && a.forehead == b.forehead && a.jaw == b.jaw && a.chin == b.chin && a.neck == b.neck;
      };
      if (head_roots != s.strands || !same_shape(head_shape, s.head_shape)) {
        ProceduralHeadOptions head_options;
        head_options.num_roots = s.strands;
        head_options.shape = s.head_shape;
        head = BuildProceduralHead(head_options);
        head_roots = s.strands;
        head_shape = s.head_shape;
      }
      HairGrowthOptions growth;
      growth.vertices_per_strand = s.vertices;
      SceneOptions scene_options = s.Options();
      scene_options.render.face_landmarks = head.landmarks;
      const HairModel hair = GrowHairstyle(head, style, growth);
      if (s.hat) scene_options.render.wear.push_back(WornHat(head, hair, s.hat_colour));
      if (s.glasses) scene_options.render.wear.push_back(WornGlasses(head));
      RenderScene(hair, head.mesh, scene_options, output / s.name, [&](std::size_t frame, std::size_t) { return !progress || progress(done + frame, total); });
    }
    done += std::size_t(s.frames);
    if (progress && !progress(done, total)) throw IoError(output.string() + ": stopped after scene " + s.name + "; rerun to go on");
  }
  WriteJsonFile(output / "set.json", listing, 1);
}

}  // namespace hair

// Part C of the paper ("Face Model", issue 19) as stages of `hairrecon run`, after part B's hair
// masks (the texture leaves the hair out) and before part D:
//   head fit      the generic head's similarity and shape factors fitted to stage A's
//                 triangulated landmarks, then again with the skin stage A's depth maps see
//                 (head_fit.h), the head of that shape built and placed
//   head texture  its cylindrical texture atlas from the frames (head_texture.h)
// Output folder (written last, withdrawn at the start of stage B):
//   head.obj head.mtl head_texture.png   the fitted head with its texture (head frame, metres)
//   head.ply                             the same with vertex colours
//   landmarks.json                       the fitted head's 66 landmarks and the triangulated ones
//   scalp_roots.ply                      its 10,000 scalp roots with their normals (oriented points)
//   head_fit.json                        the fit's shape, pose and numbers (the head fit stage's
//                                        output: a rerun reads it back and builds the head again)
// Part D's regrowth grows the hair from this head's scalp, and part D works in the head frame the
// fitted head implies (FaceModelOptions::refine_head_frame). The non-rigid displacement is built
// but off (SkinFitOptions::non_rigid: the depth maps' biases on skin made it worse).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "recon/a_head_shape/head_shape.h"
#include "recon/b_strands_2d/images_to_strands_2d.h"
#include "recon/c_face/head_fit.h"
#include "recon/c_face/head_texture.h"

namespace hair {

class StageRunner;

struct FaceModelOptions {
  /// false (`--no-head-fit`): no part C; the generic head is written under the hair instead.
  bool enabled = true;
  /// Part D works in the head frame the fitted head implies (ImpliedHeadFrame: the database's
  /// styles then sit on the person's face), its files moved back into stage A's frame, that of
  /// cameras.json; false (`--stage-a-frame`): part D works in stage A's head frame.
  bool refine_head_frame = true;
  /// When stage A's head frame rests on a few frames' landmarks fitted by reprojection (no
  /// triangulated landmarks, issue 21), the fit starts from the generic head's landmarks where
  /// that frame put them, and the skin the depth maps see refits the pose. false: no fit then
  /// (the generic head stands in, as before).
  bool fit_reprojected_frame = true;
  /// When stage A found no face at all (its frame from the cameras and the silhouette, the face's
  /// direction from skin colours), the face's direction is found again from the skin that the
  /// hair network does not call hair (FaceDirectionFromSkin). Where the two differ by more than
  /// `min_face_turn` degrees, the network's stands and the fit starts from the generic head's
  /// landmarks turned to it; otherwise, or when false, there is no fit (the generic head stands in).
  bool fit_silhouette_frame = true;
  double min_face_turn = 45;
  /// Where the fit starts from the generic head (a few frames' fit, the silhouette's frame), the
  /// face's direction came from landmarks too few or too poor to triangulate, or from skin
  /// colours: tens of degrees off at worst (wear-2 of the wear set, glasses and a bob: 22). The
  /// skin fit only refines it within about 10 degrees, so it starts from each turn about the
  /// vertical within +-`yaw_search_degrees` in steps of `yaw_search_step_degrees`, and the fit
  /// whose head lies closest to the skin the depth maps see (SkinDistanceScore over the skin
  /// within 4 cm of the generic head, capped at 1 cm) goes on. 0: the one start.
  double yaw_search_degrees = 30;
  double yaw_search_step_degrees = 7.5;
  /// Where stage A levelled its head frame with the cameras' arc (HeadAlignment::levelling_degrees
  /// above 0), the skin refits the head's turn about the vertical but not its tilt or roll
  /// (SkinFitOptions::refit_tilt false): the arc's up is surer than the skin of depth maps made
  /// by cameras a few degrees off (benchmarks/RESULTS.md, "Part C keeps the up": the head frame
  /// after part C 2.08 -> 1.56 degrees over 32 rendered scenes, 7.5 -> 4.4 on a short interview).
  /// false: the skin refits the whole rotation.
  bool keep_levelled_up = true;
  HeadFitOptions fit;
  HeadTextureOptions texture;

  void Check() const;
  nlohmann::json ToJson() const;
};

struct FaceModelResult {
  std::optional<HeadFit> fit;
  std::optional<HeadTexture> texture;
};

extern const std::vector<std::string> kFaceModelResults;

/// The head fit's options for a run whose stage A aligned the head as `alignment`: `options.fit`,
/// with the skin's refit of the tilt off where keep_levelled_up holds and stage A levelled.
HeadFitOptions HeadFitOptionsFor(const FaceModelOptions& options, const HeadAlignment& alignment);

/// Runs part C with `runner` (current section). A fit that cannot be made (too few landmarks)
/// is a warning and no result, never an error: the generic head then stands in.
FaceModelResult RunFaceModel(const HeadShapeResult& head, const Strands2dResult& strands_2d, const FaceModelOptions& options, StageRunner& runner);

}  // namespace hair

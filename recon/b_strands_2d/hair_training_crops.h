// Training pairs for the hair network from rendered scenes (issue 17): each frame as stage B shows
// it to the network (HeadCrop's square around the cranium the true cameras project, or the whole
// frame where the head fills it, as at 60 cm), with the renderer's hair mask cut the same way, so
// the network trains on what it sees in a video.
#pragma once

#include <filesystem>
#include <string>

#include "recon/b_strands_2d/hair_segmentation.h"

namespace hair {

/// Writes output/images/<scene name>-NNNNN.png and output/masks/<scene name>-NNNNN.png (the mask
/// 0 or 255) for every `every`-th frame of the rendered scene folder `scene` (hairrecon render,
/// render-set). Each file is written atomically. Returns the number of pairs. Throws IoError or
/// FormatError naming the scene's file that is missing or unreadable, ValueError for every < 1.
int WriteHairTrainingCrops(const std::filesystem::path& scene, const std::filesystem::path& output,
                           const HairSegmentationOptions& options, int every = 1);

}  // namespace hair

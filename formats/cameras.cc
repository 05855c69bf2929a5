#include "formats/cameras.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/file_io.h"

namespace hair {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& source, const std::string& where, const std::string& what) {
  throw FormatError(source + ": " + where + ": " + what);
}

double NumberField(const json& object, const char* key, const std::string& source, const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) Fail(source, where, std::string("missing \"") + key + "\" (a number)");
  if (!it->is_number()) Fail(source, where + "." + key, "expected a number");
  const double value = it->get<double>();
  if (!std::isfinite(value)) Fail(source, where + "." + key, "not a finite number");
  return value;
}

int PositiveIntField(const json& object, const char* key, const std::string& source, const std::string& where) {
  const double value = NumberField(object, key, source, where);
  if (value < 1 || value > 1 << 20 || value != std::floor(value)) Fail(source, where + "." + key, "expected a positive integer of at most 2^20");
  return static_cast<int>(value);
}

CameraIntrinsics ParseIntrinsics(const json& object, const std::string& source, const std::string& where) {
  CameraIntrinsics k;
  k.width = PositiveIntField(object, "width", source, where);
  k.height = PositiveIntField(object, "height", source, where);
  k.fx = NumberField(object, "fx", source, where);
  k.fy = NumberField(object, "fy", source, where);
  k.cx = NumberField(object, "cx", source, where);
  k.cy = NumberField(object, "cy", source, where);
  if (k.fx <= 0 || k.fy <= 0) Fail(source, where, "focal lengths fx and fy must be positive");
  return k;
}

json IntrinsicsJson(const CameraIntrinsics& k) {
  return json{{"width", k.width}, {"height", k.height}, {"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}};
}

}  // namespace

std::array<double, 3> CameraRig::Project(std::size_t f, const std::array<double, 3>& p) const {
  const CameraFrame& frame = frames.at(f);
  const auto& m = frame.world_to_camera;
  const double x = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3];
  const double y = m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7];
  const double z = m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11];
  const CameraIntrinsics& k = IntrinsicsOf(frame);
  return {k.fx * x / z + k.cx, k.fy * y / z + k.cy, z};
}

CameraRig ParseCamerasJson(std::string_view text, const std::string& source_name) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw FormatError(source_name + ": byte " + std::to_string(e.byte) + ": not valid JSON (" + e.what() + ")");
  } catch (const json::exception& e) {
    // For example a number too large for a double ("2e664").
    throw FormatError(source_name + ": not valid JSON (" + e.what() + ")");
  }
  if (!root.is_object()) Fail(source_name, "top level", "expected an object");
  CameraRig rig;
  rig.intrinsics = ParseIntrinsics(root, source_name, "top level");
  const auto frames = root.find("frames");
  if (frames == root.end() || !frames->is_array()) Fail(source_name, "top level", "missing \"frames\" (an array)");
  rig.frames.reserve(frames->size());
  for (std::size_t i = 0; i < frames->size(); ++i) {
    const json& item = (*frames)[i];
    const std::string where = "frames[" + std::to_string(i) + "]";
    if (!item.is_object()) Fail(source_name, where, "expected an object");
    CameraFrame frame;
    const auto file = item.find("file");
    if (file == item.end() || !file->is_string()) Fail(source_name, where, "missing \"file\" (a string)");
    frame.file = file->get<std::string>();
    const double index = NumberField(item, "index", source_name, where);
    if (index < 0 || index > 1e9 || index != std::floor(index)) Fail(source_name, where + ".index", "expected a non-negative integer");
    frame.index = static_cast<int>(index);
    frame.time = NumberField(item, "time", source_name, where);
    const auto pose = item.find("world_to_camera");
    if (pose == item.end() || !pose->is_array()) Fail(source_name, where, "missing \"world_to_camera\" (4x4 row-major)");
    // Accept both a flat array of 16 and an array of 4 rows of 4.
    std::vector<double> values;
    for (const json& row : *pose) {
      if (row.is_array()) {
        if (row.size() != 4) Fail(source_name, where + ".world_to_camera", "each row needs 4 numbers");
        for (const json& v : row) {
          if (!v.is_number()) Fail(source_name, where + ".world_to_camera", "expected numbers");
          values.push_back(v.get<double>());
        }
      } else if (row.is_number()) {
        values.push_back(row.get<double>());
      } else {
        Fail(source_name, where + ".world_to_camera", "expected numbers");
      }
    }
    if (values.size() != 16) Fail(source_name, where + ".world_to_camera", "expected 16 numbers, found " + std::to_string(values.size()));
    for (int k = 0; k < 16; ++k) {
      if (!std::isfinite(values[k])) Fail(source_name, where + ".world_to_camera", "not a finite number");
      frame.world_to_camera[k] = values[k];
    }
    const auto& m = frame.world_to_camera;
    if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1) Fail(source_name, where + ".world_to_camera", "the last row must be 0 0 0 1");
    // The rotation block must be orthonormal with determinant +1.
    double max_error = 0;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        double dot = 0;
        for (int k = 0; k < 3; ++k) dot += m[4 * a + k] * m[4 * b + k];
        max_error = std::max(max_error, std::abs(dot - (a == b ? 1.0 : 0.0)));
      }
    }
    const double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) + m[2] * (m[4] * m[9] - m[5] * m[8]);
    if (max_error > 1e-4 || det < 0) Fail(source_name, where + ".world_to_camera", "the 3x3 block is not a rotation (orthonormal, det +1)");
    if (item.contains("width") || item.contains("fx")) frame.intrinsics = ParseIntrinsics(item, source_name, where);
    rig.frames.push_back(std::move(frame));
  }
  return rig;
}

CameraRig ReadCamerasJson(const std::filesystem::path& path) {
  const auto bytes = ReadFileBytes(path);
  return ParseCamerasJson(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path.string());
}

std::string CamerasToJson(const CameraRig& rig) {
  json root = IntrinsicsJson(rig.intrinsics);
  json frames = json::array();
  for (const CameraFrame& frame : rig.frames) {
    json item{{"file", frame.file}, {"index", frame.index}, {"time", frame.time}};
    json pose = json::array();
    for (int r = 0; r < 4; ++r) pose.push_back({frame.world_to_camera[4 * r], frame.world_to_camera[4 * r + 1],
                                                frame.world_to_camera[4 * r + 2], frame.world_to_camera[4 * r + 3]});
    item["world_to_camera"] = pose;
    if (frame.intrinsics) item.update(IntrinsicsJson(*frame.intrinsics));
    frames.push_back(std::move(item));
  }
  root["frames"] = std::move(frames);
  return root.dump(2) + "\n";
}

void WriteCamerasJson(const CameraRig& rig, const std::filesystem::path& path) {
  WriteFileAtomically(path, CamerasToJson(rig));
}

}  // namespace hair

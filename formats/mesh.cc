#include "formats/mesh.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string_view>

#include "base/errors.h"
#include "base/file_io.h"

namespace hair {
namespace {

using OmMesh = OpenMesh::TriMesh_ArrayKernelT<>;

std::string LowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

void CheckMeshExtension(const std::filesystem::path& path) {
  const std::string ext = LowerExtension(path);
  if (ext != ".obj" && ext != ".ply" && ext != ".off") {
    throw ValueError(path.string() + ": unknown mesh extension \"" + ext + "\"; expected .obj, .ply or .off");
  }
}

// OpenMesh prints to its own streams (the OBJ writer announces itself); a library never prints.
void SilenceOpenMesh() {
  static const bool silenced = [] {
    omout().disable();
    omlog().disable();
    omerr().disable();
    return true;
  }();
  (void)silenced;
}

// Vertex and face counts that an OFF or PLY header announces (OBJ has none). OpenMesh accepts a
// file that ends early and invents vertices for it, so the reader compares against these.
struct AnnouncedCounts {
  bool known = false;
  std::uint64_t vertices = 0, faces = 0;
};

AnnouncedCounts ReadAnnouncedCounts(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  AnnouncedCounts counts;
  const std::string ext = LowerExtension(path);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), std::min<std::size_t>(bytes.size(), 1 << 16));
  auto fail = [&](const std::string& what) { throw FormatError(path.string() + ": byte 0: " + what); };
  if (ext == ".off") {
    std::size_t pos = 0;
    std::vector<std::uint64_t> numbers;
    bool magic = false;
    while (pos < text.size() && numbers.size() < 2) {
      std::size_t end = text.find('\n', pos);
      if (end == std::string_view::npos) end = text.size();
      std::string line(text.substr(pos, end - pos));
      pos = end + 1;
      if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
      std::size_t at = 0;
      if (!magic) {
        at = line.find("OFF");
        if (at == std::string::npos) {
          if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
          fail("expected the OFF header");
        }
        magic = true;
        at += 3;
      }
      const char* cursor = line.c_str() + at;
      char* next = nullptr;
      while (numbers.size() < 2) {
        const unsigned long long value = std::strtoull(cursor, &next, 10);
        if (next == cursor) break;
        numbers.push_back(value);
        cursor = next;
      }
    }
    if (numbers.size() < 2) fail("the OFF header has no vertex and face counts");
    counts = {true, numbers[0], numbers[1]};
  } else if (ext == ".ply") {
    const std::size_t end = text.find("end_header");
    if (end == std::string_view::npos) fail("the PLY header has no end_header");
    auto element_count = [&](std::string_view name) -> std::uint64_t {
      const std::string key = "element " + std::string(name) + " ";
      const std::size_t at = text.substr(0, end).find(key);
      return at == std::string_view::npos ? 0 : std::strtoull(text.data() + at + key.size(), nullptr, 10);
    };
    counts = {true, element_count("vertex"), element_count("face")};
  }
  return counts;
}

}  // namespace

void TriangleMesh::Validate(const std::string& source_name) const {
  auto fail = [&](const std::string& what) { throw ValueError(source_name + ": " + what); };
  if (vertices.size() % 3 != 0) fail("vertex array length is not a multiple of 3");
  if (faces.size() % 3 != 0) fail("face array length is not a multiple of 3");
  if (!normals.empty() && normals.size() != vertices.size()) fail("normal array does not have 3 values per vertex");
  if (!texcoords.empty() && texcoords.size() != 2 * num_vertices()) fail("texcoord array does not have 2 values per vertex");
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (faces[i] >= num_vertices()) fail("face " + std::to_string(i / 3) + " refers to vertex " + std::to_string(faces[i]) + ", past the last");
  }
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (!std::isfinite(vertices[i])) fail("vertex " + std::to_string(i / 3) + " is not finite");
  }
}

TriangleMesh ReadTriangleMesh(const std::filesystem::path& path) {
  SilenceOpenMesh();
  CheckMeshExtension(path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IoError(path.string() + ": no such file");
  OmMesh om;
  om.request_vertex_normals();
  om.request_vertex_texcoords2D();
  OpenMesh::IO::Options options;
  options += OpenMesh::IO::Options::VertexNormal;
  options += OpenMesh::IO::Options::VertexTexCoord;
  if (!OpenMesh::IO::read_mesh(om, path.string(), options)) {
    throw FormatError(path.string() + ": byte 0: OpenMesh could not parse it as a " + LowerExtension(path).substr(1) + " mesh");
  }
  const AnnouncedCounts announced = ReadAnnouncedCounts(path, ReadFileBytes(path));
  if (announced.known && (om.n_vertices() != announced.vertices || om.n_faces() < announced.faces)) {
    throw FormatError(path.string() + ": the header announces " + std::to_string(announced.vertices) + " vertices and " +
                      std::to_string(announced.faces) + " faces, but " + std::to_string(om.n_vertices()) + " vertices and " +
                      std::to_string(om.n_faces()) + " faces could be read (truncated, or faces that are not manifold)");
  }
  TriangleMesh mesh;
  mesh.vertices.reserve(3 * om.n_vertices());
  for (const auto& vh : om.vertices()) {
    const auto& p = om.point(vh);
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(p[k])) throw FormatError(path.string() + ": vertex " + std::to_string(vh.idx()) + " is not finite");
      mesh.vertices.push_back(p[k]);
    }
  }
  for (const auto& fh : om.faces()) {
    for (const auto& vh : om.fv_range(fh)) mesh.faces.push_back(static_cast<std::uint32_t>(vh.idx()));
  }
  if (options.check(OpenMesh::IO::Options::VertexNormal)) {
    for (const auto& vh : om.vertices()) {
      const auto& n = om.normal(vh);
      mesh.normals.insert(mesh.normals.end(), {n[0], n[1], n[2]});
    }
  }
  if (options.check(OpenMesh::IO::Options::VertexTexCoord)) {
    for (const auto& vh : om.vertices()) {
      const auto& t = om.texcoord2D(vh);
      mesh.texcoords.insert(mesh.texcoords.end(), {t[0], t[1]});
    }
  }
  mesh.Validate(path.string());
  return mesh;
}

void WriteTriangleMesh(const TriangleMesh& mesh, const std::filesystem::path& path) {
  SilenceOpenMesh();
  CheckMeshExtension(path);
  mesh.Validate(path.string());
  OmMesh om;
  std::vector<OmMesh::VertexHandle> handles;
  handles.reserve(mesh.num_vertices());
  const bool with_normals = !mesh.normals.empty(), with_texcoords = !mesh.texcoords.empty();
  if (with_normals) om.request_vertex_normals();
  if (with_texcoords) om.request_vertex_texcoords2D();
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    const auto vh = om.add_vertex(OmMesh::Point(mesh.vertices[3 * v], mesh.vertices[3 * v + 1], mesh.vertices[3 * v + 2]));
    if (with_normals) om.set_normal(vh, OmMesh::Normal(mesh.normals[3 * v], mesh.normals[3 * v + 1], mesh.normals[3 * v + 2]));
    if (with_texcoords) om.set_texcoord2D(vh, OmMesh::TexCoord2D(mesh.texcoords[2 * v], mesh.texcoords[2 * v + 1]));
    handles.push_back(vh);
  }
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto fh = om.add_face(handles[mesh.faces[3 * f]], handles[mesh.faces[3 * f + 1]], handles[mesh.faces[3 * f + 2]]);
    if (!fh.is_valid()) {
      throw ValueError(path.string() + ": face " + std::to_string(f) + " is not manifold; OpenMesh cannot store it");
    }
  }
  OpenMesh::IO::Options options;
  if (LowerExtension(path) == ".ply") options += OpenMesh::IO::Options::Binary;
  if (with_normals) options += OpenMesh::IO::Options::VertexNormal;
  if (with_texcoords) options += OpenMesh::IO::Options::VertexTexCoord;
  AtomicOutputPath output(path);
  // OpenMesh picks the writer by extension: give the temporary file the same one.
  std::filesystem::path temporary = output.temporary_path();
  temporary += path.extension();
  if (!OpenMesh::IO::write_mesh(om, temporary.string(), options)) {
    std::error_code ec;
    std::filesystem::remove(temporary, ec);
    throw IoError(path.string() + ": OpenMesh could not write the mesh");
  }
  std::error_code ec;
  std::filesystem::rename(temporary, output.temporary_path(), ec);
  if (ec) throw IoError(path.string() + ": " + ec.message());
  output.Commit();
}

std::array<float, 6> MeshBounds(const TriangleMesh& mesh) {
  std::array<float, 6> bounds{};
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    for (int k = 0; k < 3; ++k) {
      const float x = mesh.vertices[3 * v + k];
      bounds[k] = v == 0 ? x : std::min(bounds[k], x);
      bounds[3 + k] = v == 0 ? x : std::max(bounds[3 + k], x);
    }
  }
  return bounds;
}

void AppendMesh(TriangleMesh& a, const TriangleMesh& b) {
  const auto offset = std::uint32_t(a.num_vertices());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (std::uint32_t f : b.faces) a.faces.push_back(f + offset);
  a.normals.clear(), a.texcoords.clear();
}

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const float* a = &mesh.vertices[3 * mesh.faces[3 * f]];
    const float* b = &mesh.vertices[3 * mesh.faces[3 * f + 1]];
    const float* c = &mesh.vertices[3 * mesh.faces[3 * f + 2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double cross[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    area += 0.5 * std::sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]);
  }
  return area;
}

}  // namespace hair

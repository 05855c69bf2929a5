// Triangle meshes (heads, rough hair meshes, visual hulls) and their OBJ/PLY/OFF files, read and
// written through OpenMesh.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace hair {

struct TriangleMesh {
  /// #V by 3 vertex positions, metres.
  std::vector<float> vertices;
  /// #F by 3 vertex indices, counter-clockwise seen from outside.
  std::vector<std::uint32_t> faces;
  /// Empty, or #V by 3 unit normals.
  std::vector<float> normals;
  /// Empty, or #V by 2 texture coordinates in [0, 1].
  std::vector<float> texcoords;

  std::size_t num_vertices() const { return vertices.size() / 3; }
  std::size_t num_faces() const { return faces.size() / 3; }

  /// Checks sizes, index ranges and finiteness; throws ValueError naming `source_name`.
  void Validate(const std::string& source_name) const;
};

/// Reads .obj, .ply or .off (by extension; OpenMesh parses). Polygons are triangulated.
/// Throws IoError / FormatError naming the file.
TriangleMesh ReadTriangleMesh(const std::filesystem::path& path);

/// Writes .obj, .ply (binary) or .off atomically.
void WriteTriangleMesh(const TriangleMesh& mesh, const std::filesystem::path& path);

/// Min xyz then max xyz of the vertices, metres; all zero for an empty mesh.
std::array<float, 6> MeshBounds(const TriangleMesh& mesh);

/// `b`'s vertices and faces appended to `a`'s (one mesh of both; normals and texture
/// coordinates are dropped, since either may lack them).
void AppendMesh(TriangleMesh& a, const TriangleMesh& b);

/// Surface area, in square metres.
double SurfaceArea(const TriangleMesh& mesh);

}  // namespace hair

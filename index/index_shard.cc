// HDF5's C++ API is included here only.
#include "index/index_shard.h"

#include <H5Cpp.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <mutex>
#include <type_traits>

#include "base/errors.h"
#include "base/file_io.h"
#include "index/stored_kdtree.h"

namespace hair {
namespace {

template <typename T>
const H5::PredType& TypeOf() {
  if constexpr (std::is_same_v<T, float>) return H5::PredType::NATIVE_FLOAT;
  else if constexpr (std::is_same_v<T, std::uint32_t>) return H5::PredType::NATIVE_UINT32;
  else if constexpr (std::is_same_v<T, std::uint64_t>) return H5::PredType::NATIVE_UINT64;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return H5::PredType::NATIVE_UINT16;
  else if constexpr (std::is_same_v<T, std::int8_t>) return H5::PredType::NATIVE_INT8;
  else return H5::PredType::NATIVE_UINT8;
}

// Positions as uint16 steps within a box (min xyz, max xyz).
void QuantiseInBox(const std::vector<float>& positions, const std::array<float, 6>& box, std::vector<std::uint16_t>& out) {
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const int k = int(i % 3);
    const double extent = double(box[3 + k]) - box[k];
    const double q = extent > 0 ? std::round((double(positions[i]) - box[k]) / extent * 65535.0) : 0.0;
    out.push_back(static_cast<std::uint16_t>(std::clamp(q, 0.0, 65535.0)));
  }
}

std::vector<float> DequantiseInBox(const std::uint16_t* q, std::size_t count, const float* box) {
  // The same arithmetic for every reader and writer: the stored k-d tree order is defined on the
  // decoded values, so they must not change by a rounding. Triples, without a division by 3.
  std::vector<float> positions(count);
  const double low[3] = {box[0], box[1], box[2]};
  const double extent[3] = {double(box[3]) - box[0], double(box[4]) - box[1], double(box[5]) - box[2]};
  std::size_t i = 0;
  for (; i + 2 < count; i += 3) {
    for (std::size_t k = 0; k < 3; ++k) positions[i + k] = float(low[k] + extent[k] * (q[i + k] / 65535.0));
  }
  for (std::size_t k = 0; i < count; ++i, ++k) positions[i] = float(low[k] + extent[k] * (q[i] / 65535.0));
  return positions;
}

void QuantiseTangents(const std::vector<float>& tangents, std::vector<std::int8_t>& out) {
  for (float t : tangents) out.push_back(static_cast<std::int8_t>(std::clamp(std::lround(127.0f * t), -127l, 127l)));
}

// Unit tangents from int8 triples; a zero triple (not written by this toolkit) stays zero, which is
// compatible with no query tangent.
std::vector<float> DequantiseTangents(const std::int8_t* q, std::size_t count) {
  // 1 / |q| by the squared length (at most 3 x 128^2): retrieval decodes thousands of styles' samples
  // a query, and a square root and three divisions a sample were a tenth of its exact stage.
  static const std::vector<float> inverse_length = [] {
    std::vector<float> table(3 * 128 * 128 + 1, 0.0f);
    for (std::size_t n2 = 1; n2 < table.size(); ++n2) table[n2] = 1.0f / std::sqrt(float(n2));
    return table;
  }();
  std::vector<float> tangents(count);
  for (std::size_t i = 0; i + 2 < count; i += 3) {
    const int n2 = int(q[i]) * q[i] + int(q[i + 1]) * q[i + 1] + int(q[i + 2]) * q[i + 2];
    const float inverse = inverse_length[std::size_t(n2)];
    for (std::size_t k = 0; k < 3; ++k) tangents[i + k] = float(q[i + k]) * inverse;
  }
  return tangents;
}

OrientedPoints DecodeSamples(const std::uint16_t* positions, const std::int8_t* tangents, std::size_t count, const StyleRecord& r) {
  OrientedPoints samples;
  samples.positions = DequantiseInBox(positions, 3 * count, r.strand_bounds.data());
  samples.tangents = DequantiseTangents(tangents, 3 * count);
  return samples;
}

// `compress`: shuffled and deflated. The samples are not: retrieval reads hundreds of styles' per
// query, and deflate saved only 12% of their bytes at 1.6 ms a style (benchmarks/RESULTS.md).
template <typename T>
void WriteColumn(H5::H5File& file, const char* name, const std::vector<T>& values, hsize_t columns, bool compress = true) {
  const hsize_t rows = columns > 0 ? values.size() / columns : 0;
  const hsize_t dims[2] = {rows, columns};
  H5::DataSpace space(columns == 1 ? 1 : 2, dims);
  H5::DSetCreatPropList plist;
  // No modification times: the same shard must give the same bytes (resume, checksums).
  H5Pset_obj_track_times(plist.getId(), 0);
  if (rows > 0) {
    const hsize_t chunk[2] = {std::min<hsize_t>(rows, std::max<hsize_t>(1, 16384 / columns)), columns};
    plist.setChunk(columns == 1 ? 1 : 2, chunk);
    if (compress) {
      plist.setShuffle();
      plist.setDeflate(4);
    }
  }
  H5::DataSet dataset = file.createDataSet(name, TypeOf<T>(), space, plist);
  if (rows > 0) dataset.write(values.data(), TypeOf<T>());
}

void WriteStringAttribute(H5::H5File& file, const char* name, const std::string& value) {
  H5::StrType type(H5::PredType::C_S1, std::max<std::size_t>(1, value.size()));
  H5::Attribute attribute = file.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  attribute.write(type, value.empty() ? std::string(1, '\0') : value);
}

std::string ReadStringAttribute(const H5::H5File& file, const char* name, const std::string& path) {
  if (!file.attrExists(name)) throw FormatError(path + ": attribute \"" + name + "\" is missing");
  H5::Attribute attribute = file.openAttribute(name);
  H5::StrType type = attribute.getStrType();
  if (type.getSize() > (64u << 20)) throw FormatError(path + ": attribute \"" + name + "\" is implausibly large");
  std::string value;
  attribute.read(type, value);
  return value.c_str();  // Drop padding NULs.
}

template <typename T>
std::vector<T> ReadColumn(const H5::H5File& file, const char* name, hsize_t columns, const std::string& path) {
  if (!file.nameExists(name)) throw FormatError(path + ": dataset \"" + std::string(name) + "\" is missing");
  H5::DataSet dataset = file.openDataSet(name);
  H5::DataSpace space = dataset.getSpace();
  const int rank = space.getSimpleExtentNdims();
  hsize_t dims[2] = {0, 1};
  if (rank < 1 || rank > 2) throw FormatError(path + ": dataset \"" + std::string(name) + "\" has rank " + std::to_string(rank));
  space.getSimpleExtentDims(dims);
  if ((rank == 1 && columns != 1) || (rank == 2 && dims[1] != columns)) {
    throw FormatError(path + ": dataset \"" + std::string(name) + "\" has " + std::to_string(rank == 2 ? dims[1] : 1) + " columns; expected " +
                      std::to_string(columns));
  }
  if (dims[0] > (std::uint64_t(1) << 34) / columns) throw FormatError(path + ": dataset \"" + std::string(name) + "\" is implausibly large");
  std::vector<T> values(dims[0] * columns);
  if (!values.empty()) dataset.read(values.data(), TypeOf<T>());
  return values;
}

void CheckOffsets(const std::vector<std::uint64_t>& offsets, std::size_t styles, std::size_t rows, const char* name, const std::string& path) {
  if (offsets.size() != styles + 1 || offsets.front() != 0 || offsets.back() != rows) {
    throw FormatError(path + ": dataset \"" + std::string(name) + "\" does not delimit " + std::to_string(styles) + " styles over " +
                      std::to_string(rows) + " rows");
  }
  for (std::size_t i = 0; i < styles; ++i) {
    if (offsets[i + 1] < offsets[i]) throw FormatError(path + ": dataset \"" + std::string(name) + "\" decreases at style " + std::to_string(i));
  }
}

void CheckFinite(const std::vector<float>& values, const char* name, const std::string& path) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) throw FormatError(path + ": dataset \"" + std::string(name) + "\" value " + std::to_string(i) + " is not finite");
  }
}

IndexShard ReadHeader(const H5::H5File& file, const std::string& path) {
  IndexShard shard;
  if (ReadStringAttribute(file, "magic", path) != kIndexShardMagic) throw FormatError(path + ": not an index shard (wrong magic)");
  if (!file.attrExists("format_version")) throw FormatError(path + ": attribute \"format_version\" is missing");
  file.openAttribute("format_version").read(H5::PredType::NATIVE_UINT32, &shard.version);
  if (shard.version >= kIndexShardVersion1 && shard.version < kIndexShardVersionCurrent) {
    throw FormatError(path + ": shard format version " + std::to_string(shard.version) + " is no longer read: rebuild the index with `hairindex build`");
  }
  if (shard.version != kIndexShardVersionCurrent) {
    throw FormatError(path + ": shard format version " + std::to_string(shard.version) + " is not one this build reads (" + std::to_string(kIndexShardVersionCurrent) + ")");
  }
  shard.build_parameters = ReadStringAttribute(file, "build_parameters", path);
  shard.inputs_signature = ReadStringAttribute(file, "inputs_signature", path);
  shard.skipped = ReadStringAttribute(file, "skipped", path);
  if (!file.attrExists("sparse_styles")) throw FormatError(path + ": attribute \"sparse_styles\" is missing");
  file.openAttribute("sparse_styles").read(H5::PredType::NATIVE_UINT64, &shard.sparse_styles);
  return shard;
}

H5::H5File OpenShard(const std::filesystem::path& path) {
  H5::Exception::dontPrint();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IoError(path.string() + ": no such shard file");
  try {
    return H5::H5File(path.string(), H5F_ACC_RDONLY);
  } catch (const H5::Exception& e) {
    throw FormatError(path.string() + ": not a readable HDF5 file (" + e.getDetailMsg() + ")");
  }
}

}  // namespace

std::uint64_t CountSparseStyles(const std::vector<StyleRecord>& records) {
  return std::uint64_t(std::count_if(records.begin(), records.end(), [](const StyleRecord& r) { return (r.flags & kStyleSparse) != 0; }));
}

void WriteIndexShard(const std::filesystem::path& path, const IndexShard& shard) {
  H5::Exception::dontPrint();
  const std::size_t n = shard.records.size();
  std::vector<std::uint64_t> ids, hashes, path_offsets{0}, vertex_offsets{0}, face_offsets{0}, sample_offsets{0};
  std::vector<std::uint8_t> paths, flags;
  std::vector<float> mesh_bounds, strand_bounds, areas, voxel_sizes, lengths;
  std::vector<std::uint16_t> vertices, sample_positions, coarse_positions;
  std::vector<std::int8_t> sample_tangents, coarse_tangents;
  std::vector<std::uint64_t> coarse_offsets{0};
  std::vector<std::uint32_t> strand_counts, faces;
  for (const StyleRecord& r : shard.records) {
    ids.push_back(r.style_id);
    hashes.push_back(r.content_hash);
    paths.insert(paths.end(), r.source_path.begin(), r.source_path.end());
    path_offsets.push_back(paths.size());
    mesh_bounds.insert(mesh_bounds.end(), r.mesh_bounds.begin(), r.mesh_bounds.end());
    strand_bounds.insert(strand_bounds.end(), r.strand_bounds.begin(), r.strand_bounds.end());
    areas.push_back(r.mesh_area);
    voxel_sizes.push_back(r.mesh_voxel_size);
    lengths.push_back(r.total_length);
    strand_counts.push_back(r.strand_count);
    flags.push_back(r.flags);
    QuantiseInBox(r.rough_mesh.vertices, r.mesh_bounds, vertices);
    vertex_offsets.push_back(vertices.size() / 3);
    faces.insert(faces.end(), r.rough_mesh.faces.begin(), r.rough_mesh.faces.end());
    face_offsets.push_back(faces.size() / 3);
    if (r.samples.tangents.size() != r.samples.positions.size()) throw ValueError(path.string() + ": style " + std::to_string(r.style_id) + ": samples and tangents differ in length");
    {
      // The samples go in stored k-d tree order, computed on the values a reader decodes.
      std::vector<std::uint16_t> positions;
      std::vector<std::int8_t> tangents;
      QuantiseInBox(r.samples.positions, r.strand_bounds, positions);
      QuantiseTangents(r.samples.tangents, tangents);
      const std::vector<std::uint32_t> order = OrderForStoredKdTree(DecodeSamples(positions.data(), tangents.data(), positions.size() / 3, r));
      const auto ordered_positions = PermuteRows(positions, order, 3);
      const auto ordered_tangents = PermuteRows(tangents, order, 3);
      sample_positions.insert(sample_positions.end(), ordered_positions.begin(), ordered_positions.end());
      sample_tangents.insert(sample_tangents.end(), ordered_tangents.begin(), ordered_tangents.end());
    }
    sample_offsets.push_back(sample_positions.size() / 3);
    if (r.coarse_samples.tangents.size() != r.coarse_samples.positions.size()) throw ValueError(path.string() + ": style " + std::to_string(r.style_id) + ": coarse samples and tangents differ in length");
    QuantiseInBox(r.coarse_samples.positions, r.strand_bounds, coarse_positions);
    QuantiseTangents(r.coarse_samples.tangents, coarse_tangents);
    coarse_offsets.push_back(coarse_positions.size() / 3);
  }
  AtomicOutputPath output(path);
  try {
    H5::FileCreatPropList create;
    H5::H5File file(output.temporary_path().string(), H5F_ACC_TRUNC, create);
    WriteStringAttribute(file, "magic", kIndexShardMagic);
    const std::uint32_t version = shard.version;
    file.createAttribute("format_version", H5::PredType::NATIVE_UINT32, H5::DataSpace(H5S_SCALAR)).write(H5::PredType::NATIVE_UINT32, &version);
    WriteStringAttribute(file, "build_parameters", shard.build_parameters);
    WriteStringAttribute(file, "inputs_signature", shard.inputs_signature);
    WriteStringAttribute(file, "skipped", shard.skipped);
    const std::uint64_t sparse = CountSparseStyles(shard.records);
    file.createAttribute("sparse_styles", H5::PredType::NATIVE_UINT64, H5::DataSpace(H5S_SCALAR)).write(H5::PredType::NATIVE_UINT64, &sparse);
    WriteColumn(file, "style_id", ids, 1);
    WriteColumn(file, "content_hash", hashes, 1);
    WriteColumn(file, "source_path", paths, 1);
    WriteColumn(file, "source_path_offsets", path_offsets, 1);
    WriteColumn(file, "mesh_bounds", mesh_bounds, 6);
    WriteColumn(file, "strand_bounds", strand_bounds, 6);
    WriteColumn(file, "mesh_area", areas, 1);
    WriteColumn(file, "mesh_voxel_size", voxel_sizes, 1);
    WriteColumn(file, "total_length", lengths, 1);
    WriteColumn(file, "strand_count", strand_counts, 1);
    WriteColumn(file, "flags", flags, 1);
    WriteColumn(file, "mesh_vertices", vertices, 3);
    WriteColumn(file, "mesh_vertex_offsets", vertex_offsets, 1);
    WriteColumn(file, "mesh_faces", faces, 3);
    WriteColumn(file, "mesh_face_offsets", face_offsets, 1);
    WriteColumn(file, "sample_positions", sample_positions, 3, /*compress=*/false);
    WriteColumn(file, "sample_tangents", sample_tangents, 3, /*compress=*/false);
    WriteColumn(file, "sample_offsets", sample_offsets, 1);
    WriteColumn(file, "coarse_positions", coarse_positions, 3);
    WriteColumn(file, "coarse_tangents", coarse_tangents, 3);
    WriteColumn(file, "coarse_offsets", coarse_offsets, 1);
    file.close();
  } catch (const H5::Exception& e) {
    throw IoError(path.string() + ": HDF5 could not write the shard (" + e.getDetailMsg() + ")");
  }
  (void)n;
  output.Commit();
}

IndexShard ReadIndexShardHeader(const std::filesystem::path& path) {
  H5::H5File file = OpenShard(path);
  try {
    return ReadHeader(file, path.string());
  } catch (const H5::Exception& e) {
    throw FormatError(path.string() + ": " + e.getDetailMsg());
  }
}

namespace {

// Rows of a dataset (its first dimension), with its rank and width checked.
hsize_t DatasetRows(const H5::H5File& file, const char* name, hsize_t columns, const std::string& path) {
  if (!file.nameExists(name)) throw FormatError(path + ": dataset \"" + std::string(name) + "\" is missing");
  H5::DataSpace space = file.openDataSet(name).getSpace();
  const int rank = space.getSimpleExtentNdims();
  hsize_t dims[2] = {0, 1};
  if (rank < 1 || rank > 2) throw FormatError(path + ": dataset \"" + std::string(name) + "\" has rank " + std::to_string(rank));
  space.getSimpleExtentDims(dims);
  if ((rank == 1 && columns != 1) || (rank == 2 && dims[1] != columns)) {
    throw FormatError(path + ": dataset \"" + std::string(name) + "\" has " + std::to_string(rank == 2 ? dims[1] : 1) + " columns; expected " + std::to_string(columns));
  }
  return dims[0];
}

// Rows [begin, end) of a 2D dataset of `columns` columns.
template <typename T>
std::vector<T> ReadRows(const H5::H5File& file, const char* name, hsize_t columns, std::uint64_t begin, std::uint64_t end) {
  std::vector<T> values((end - begin) * columns);
  if (values.empty()) return values;
  H5::DataSet dataset = file.openDataSet(name);
  H5::DataSpace space = dataset.getSpace();
  const hsize_t start[2] = {begin, 0}, count[2] = {end - begin, columns};
  space.selectHyperslab(H5S_SELECT_SET, count, start);
  H5::DataSpace memory(2, count);
  dataset.read(values.data(), TypeOf<T>(), memory, space);
  return values;
}

// Per-style metadata (every dataset but the rough meshes' vertices and faces and the samples),
// checked, with the offsets into those big datasets checked against their extents.
struct ShardMetadata {
  IndexShard shard;  // Records without rough meshes, samples and coarse samples.
  std::vector<std::uint64_t> vertex_offsets, face_offsets, sample_offsets, coarse_offsets;
  std::vector<std::uint16_t> coarse_positions;  // Quantised, as stored.
  std::vector<std::int8_t> coarse_tangents;
};

ShardMetadata ReadMetadata(const H5::H5File& file, const std::string& name) {
  ShardMetadata m;
  m.shard = ReadHeader(file, name);
  IndexShard& shard = m.shard;
  const auto ids = ReadColumn<std::uint64_t>(file, "style_id", 1, name);
  const std::size_t n = ids.size();
  const auto hashes = ReadColumn<std::uint64_t>(file, "content_hash", 1, name);
  const auto paths = ReadColumn<std::uint8_t>(file, "source_path", 1, name);
  const auto path_offsets = ReadColumn<std::uint64_t>(file, "source_path_offsets", 1, name);
  const auto mesh_bounds = ReadColumn<float>(file, "mesh_bounds", 6, name);
  const auto strand_bounds = ReadColumn<float>(file, "strand_bounds", 6, name);
  const auto areas = ReadColumn<float>(file, "mesh_area", 1, name);
  const auto voxel_sizes = ReadColumn<float>(file, "mesh_voxel_size", 1, name);
  const auto lengths = ReadColumn<float>(file, "total_length", 1, name);
  const auto strand_counts = ReadColumn<std::uint32_t>(file, "strand_count", 1, name);
  const auto flags = ReadColumn<std::uint8_t>(file, "flags", 1, name);
  m.vertex_offsets = ReadColumn<std::uint64_t>(file, "mesh_vertex_offsets", 1, name);
  m.face_offsets = ReadColumn<std::uint64_t>(file, "mesh_face_offsets", 1, name);
  m.sample_offsets = ReadColumn<std::uint64_t>(file, "sample_offsets", 1, name);
  m.coarse_offsets = ReadColumn<std::uint64_t>(file, "coarse_offsets", 1, name);
  m.coarse_positions = ReadColumn<std::uint16_t>(file, "coarse_positions", 3, name);
  m.coarse_tangents = ReadColumn<std::int8_t>(file, "coarse_tangents", 3, name);
  if (m.coarse_tangents.size() != m.coarse_positions.size()) throw FormatError(name + ": coarse_tangents and coarse_positions differ in length");
  if (hashes.size() != n || mesh_bounds.size() != 6 * n || strand_bounds.size() != 6 * n || areas.size() != n || voxel_sizes.size() != n || lengths.size() != n ||
      strand_counts.size() != n || flags.size() != n) {
    throw FormatError(name + ": the per-style datasets do not all have " + std::to_string(n) + " rows");
  }
  const hsize_t sample_rows = DatasetRows(file, "sample_positions", 3, name);
  if (DatasetRows(file, "sample_tangents", 3, name) != sample_rows) throw FormatError(name + ": sample_tangents and sample_positions differ in length");
  CheckOffsets(path_offsets, n, paths.size(), "source_path_offsets", name);
  CheckOffsets(m.vertex_offsets, n, DatasetRows(file, "mesh_vertices", 3, name), "mesh_vertex_offsets", name);
  CheckOffsets(m.face_offsets, n, DatasetRows(file, "mesh_faces", 3, name), "mesh_face_offsets", name);
  CheckOffsets(m.sample_offsets, n, sample_rows, "sample_offsets", name);
  CheckOffsets(m.coarse_offsets, n, m.coarse_positions.size() / 3, "coarse_offsets", name);
  CheckFinite(mesh_bounds, "mesh_bounds", name);
  CheckFinite(strand_bounds, "strand_bounds", name);
  CheckFinite(areas, "mesh_area", name);
  CheckFinite(voxel_sizes, "mesh_voxel_size", name);
  CheckFinite(lengths, "total_length", name);
  std::uint64_t sparse = 0;
  for (std::uint8_t f : flags) sparse += (f & kStyleSparse) ? 1 : 0;
  if (sparse != shard.sparse_styles) throw FormatError(name + ": attribute \"sparse_styles\" says " + std::to_string(shard.sparse_styles) + " but " + std::to_string(sparse) + " styles are flagged sparse");
  shard.records.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    StyleRecord& r = shard.records[i];
    r.style_id = ids[i];
    r.content_hash = hashes[i];
    r.source_path.assign(paths.begin() + path_offsets[i], paths.begin() + path_offsets[i + 1]);
    std::copy(mesh_bounds.begin() + 6 * i, mesh_bounds.begin() + 6 * i + 6, r.mesh_bounds.begin());
    std::copy(strand_bounds.begin() + 6 * i, strand_bounds.begin() + 6 * i + 6, r.strand_bounds.begin());
    r.mesh_area = areas[i];
    r.mesh_voxel_size = voxel_sizes[i];
    r.total_length = lengths[i];
    r.strand_count = strand_counts[i];
    r.flags = flags[i];
  }
  return m;
}

TriangleMesh DecodeRoughMesh(const std::uint16_t* vertices, std::size_t vertex_count, const std::uint32_t* faces, std::size_t face_count, const StyleRecord& r,
                             const std::string& name) {
  TriangleMesh mesh;
  mesh.vertices = DequantiseInBox(vertices, 3 * vertex_count, r.mesh_bounds.data());
  mesh.faces.assign(faces, faces + 3 * face_count);
  for (std::uint32_t f : mesh.faces) {
    if (f >= vertex_count) throw FormatError(name + ": style " + std::to_string(r.style_id) + ": a rough-mesh face refers to vertex " + std::to_string(f) + " of " + std::to_string(vertex_count));
  }
  return mesh;
}

}  // namespace

IndexShard ReadIndexShard(const std::filesystem::path& path) {
  const std::string name = path.string();
  H5::H5File file = OpenShard(path);
  try {
    ShardMetadata m = ReadMetadata(file, name);
    const auto vertices = ReadColumn<std::uint16_t>(file, "mesh_vertices", 3, name);
    const auto faces = ReadColumn<std::uint32_t>(file, "mesh_faces", 3, name);
    const auto positions = ReadColumn<std::uint16_t>(file, "sample_positions", 3, name);
    const auto tangents = ReadColumn<std::int8_t>(file, "sample_tangents", 3, name);
    for (std::size_t i = 0; i < m.shard.records.size(); ++i) {
      StyleRecord& r = m.shard.records[i];
      r.rough_mesh = DecodeRoughMesh(vertices.data() + 3 * m.vertex_offsets[i], m.vertex_offsets[i + 1] - m.vertex_offsets[i], faces.data() + 3 * m.face_offsets[i],
                                     m.face_offsets[i + 1] - m.face_offsets[i], r, name);
      r.samples = DecodeSamples(positions.data() + 3 * m.sample_offsets[i], tangents.data() + 3 * m.sample_offsets[i], m.sample_offsets[i + 1] - m.sample_offsets[i], r);
      r.coarse_samples = DecodeSamples(m.coarse_positions.data() + 3 * m.coarse_offsets[i], m.coarse_tangents.data() + 3 * m.coarse_offsets[i],
                                       m.coarse_offsets[i + 1] - m.coarse_offsets[i], r);
    }
    return std::move(m.shard);
  } catch (const H5::Exception& e) {
    throw FormatError(name + ": " + e.getDetailMsg());
  }
}

namespace {

// Rows of a chunked, unfiltered dataset read straight from the file. Through HDF5 every read takes
// its global lock, and retrieval reads thousands of styles' samples per query on every core. The
// writer stores the samples chunked and unfiltered, so a chunk's bytes are its rows as they are:
// HDF5 says where each chunk lies (once per chunk, under the lock) and the rows are read with
// pread, by any number of threads at once. Anything else (another layout, a filter, a non-native
// type, a chunk out of the file) leaves `usable()` false or `Read` false: the caller reads through
// HDF5 instead.
class DirectRows {
 public:
  DirectRows() = default;
  DirectRows(const H5::H5File& file, const char* name, const H5::PredType& native, std::size_t element_size, int fd, std::uint64_t file_size) : fd_(fd), file_size_(file_size) {
    if (fd < 0 || !file.nameExists(name)) return;
    dataset_ = file.openDataSet(name);
    const H5::DSetCreatPropList plist = dataset_.getCreatePlist();
    const H5::DataSpace space = dataset_.getSpace();
    hsize_t dims[2] = {0, 0}, chunk[2] = {0, 0};
    if (H5Pget_layout(plist.getId()) != H5D_CHUNKED || H5Pget_nfilters(plist.getId()) != 0 || space.getSimpleExtentNdims() != 2 ||
        H5Pget_chunk(plist.getId(), 2, chunk) != 2 || chunk[0] == 0 || chunk[1] == 0) {
      return;
    }
    space.getSimpleExtentDims(dims);
    const H5::DataType type = dataset_.getDataType();
    if (chunk[1] != dims[1] || !(type == native) || type.getSize() != element_size) return;
    chunk_rows_ = chunk[0];
    row_bytes_ = std::size_t(dims[1]) * element_size;
    rows_ = dims[0];
    chunks_ = std::size_t((rows_ + chunk_rows_ - 1) / chunk_rows_);
    addresses_ = std::make_unique<std::atomic<std::uint64_t>[]>(chunks_);
  }

  bool usable() const { return addresses_ != nullptr; }

  // Rows [begin, end) into `out`; `mutex` guards the HDF5 lookups. False: read through HDF5.
  bool Read(std::mutex& mutex, std::uint64_t begin, std::uint64_t end, void* out) const {
    if (!usable() || end > rows_ || begin > end) return false;
    auto* bytes = static_cast<unsigned char*>(out);
    for (std::uint64_t row = begin; row < end;) {
      const std::size_t c = std::size_t(row / chunk_rows_);
      const std::uint64_t address = ChunkAddress(mutex, c);
      if (address == kUnusable) return false;
      const std::uint64_t last = std::min<std::uint64_t>(end, (c + 1) * chunk_rows_);
      const std::size_t length = std::size_t(last - row) * row_bytes_;
      const off_t at = off_t(address + (row - c * chunk_rows_) * row_bytes_);
      for (std::size_t got = 0; got < length;) {
        const ssize_t n = ::pread(fd_, bytes + got, length - got, at + off_t(got));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        got += std::size_t(n);
      }
      bytes += length;
      row = last;
    }
    return true;
  }

 private:
  static constexpr std::uint64_t kUnknown = 0, kUnusable = ~std::uint64_t(0);  // 0: the superblock, never a chunk.

  std::uint64_t ChunkAddress(std::mutex& mutex, std::size_t c) const {
    std::uint64_t address = addresses_[c].load(std::memory_order_acquire);
    if (address != kUnknown) return address;
    std::lock_guard lock(mutex);
    const hsize_t offset[2] = {hsize_t(c) * chunk_rows_, 0};
    unsigned filter_mask = 0;
    haddr_t where = HADDR_UNDEF;
    hsize_t size = 0;
    address = kUnusable;
    if (H5Dget_chunk_info_by_coord(dataset_.getId(), offset, &filter_mask, &where, &size) >= 0 && where != HADDR_UNDEF && filter_mask == 0 &&
        size == chunk_rows_ * row_bytes_ && where > 0 && where <= file_size_ && size <= file_size_ - where) {
      address = where;
    }
    addresses_[c].store(address, std::memory_order_release);
    return address;
  }

  H5::DataSet dataset_;
  int fd_ = -1;
  std::uint64_t file_size_ = 0, rows_ = 0;
  hsize_t chunk_rows_ = 0;
  std::size_t row_bytes_ = 0, chunks_ = 0;
  std::unique_ptr<std::atomic<std::uint64_t>[]> addresses_;
};

}  // namespace

struct IndexShardReader::Impl {
  std::string name;
  H5::H5File file;
  ShardMetadata metadata;
  // HDF5 is built thread-safe (one global lock); this lock keeps the open file's use simple.
  mutable std::mutex mutex;
  int fd = -1;  // The same file, for DirectRows.
  DirectRows positions, tangents;

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }
};

IndexShardReader::IndexShardReader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()) {
  impl_->name = path.string();
  impl_->file = OpenShard(path);
  try {
    impl_->metadata = ReadMetadata(impl_->file, impl_->name);
    // Direct reads need file addresses that are byte offsets: no user block before HDF5's data.
    hsize_t user_block = 0;
    const H5::FileCreatPropList creation = impl_->file.getCreatePlist();
    struct stat status {};
    if (H5Pget_userblock(creation.getId(), &user_block) >= 0 && user_block == 0) {
      impl_->fd = ::open(impl_->name.c_str(), O_RDONLY | O_CLOEXEC);
      if (impl_->fd >= 0 && ::fstat(impl_->fd, &status) == 0) {
        impl_->positions = DirectRows(impl_->file, "sample_positions", H5::PredType::NATIVE_UINT16, sizeof(std::uint16_t), impl_->fd, std::uint64_t(status.st_size));
        impl_->tangents = DirectRows(impl_->file, "sample_tangents", H5::PredType::NATIVE_INT8, sizeof(std::int8_t), impl_->fd, std::uint64_t(status.st_size));
      }
    }
  } catch (const H5::Exception& e) {
    throw FormatError(impl_->name + ": " + e.getDetailMsg());
  }
}

IndexShardReader::~IndexShardReader() = default;
IndexShardReader::IndexShardReader(IndexShardReader&&) noexcept = default;
IndexShardReader& IndexShardReader::operator=(IndexShardReader&&) noexcept = default;

const IndexShard& IndexShardReader::metadata() const { return impl_->metadata.shard; }

OrientedPoints IndexShardReader::CoarseSamples(std::size_t i) const {
  const ShardMetadata& m = impl_->metadata;
  return DecodeSamples(m.coarse_positions.data() + 3 * m.coarse_offsets.at(i), m.coarse_tangents.data() + 3 * m.coarse_offsets[i], m.coarse_offsets[i + 1] - m.coarse_offsets[i],
                       m.shard.records.at(i));
}

std::size_t IndexShardReader::sample_count(std::size_t i) const { return impl_->metadata.sample_offsets.at(i + 1) - impl_->metadata.sample_offsets[i]; }

std::size_t IndexShardReader::coarse_count(std::size_t i) const { return impl_->metadata.coarse_offsets.at(i + 1) - impl_->metadata.coarse_offsets[i]; }

OrientedPoints IndexShardReader::ReadSamples(std::size_t i) const {
  const ShardMetadata& m = impl_->metadata;
  const StyleRecord& r = m.shard.records.at(i);
  {
    const std::uint64_t begin = m.sample_offsets[i], end = m.sample_offsets[i + 1];
    std::vector<std::uint16_t> positions(3 * (end - begin));
    std::vector<std::int8_t> tangents(3 * (end - begin));
    if (impl_->positions.Read(impl_->mutex, begin, end, positions.data()) && impl_->tangents.Read(impl_->mutex, begin, end, tangents.data())) {
      return DecodeSamples(positions.data(), tangents.data(), end - begin, r);
    }
  }
  std::lock_guard lock(impl_->mutex);
  try {
    const auto positions = ReadRows<std::uint16_t>(impl_->file, "sample_positions", 3, m.sample_offsets[i], m.sample_offsets[i + 1]);
    const auto tangents = ReadRows<std::int8_t>(impl_->file, "sample_tangents", 3, m.sample_offsets[i], m.sample_offsets[i + 1]);
    return DecodeSamples(positions.data(), tangents.data(), positions.size() / 3, r);
  } catch (const H5::Exception& e) {
    throw FormatError(impl_->name + ": style " + std::to_string(r.style_id) + ": " + e.getDetailMsg());
  }
}

TriangleMesh IndexShardReader::ReadRoughMesh(std::size_t i) const {
  const ShardMetadata& m = impl_->metadata;
  const StyleRecord& r = m.shard.records.at(i);
  std::lock_guard lock(impl_->mutex);
  try {
    const auto vertices = ReadRows<std::uint16_t>(impl_->file, "mesh_vertices", 3, m.vertex_offsets[i], m.vertex_offsets[i + 1]);
    const auto faces = ReadRows<std::uint32_t>(impl_->file, "mesh_faces", 3, m.face_offsets[i], m.face_offsets[i + 1]);
    return DecodeRoughMesh(vertices.data(), vertices.size() / 3, faces.data(), faces.size() / 3, r, impl_->name);
  } catch (const H5::Exception& e) {
    throw FormatError(impl_->name + ": style " + std::to_string(r.style_id) + ": " + e.getDetailMsg());
  }
}

}  // namespace hair

#include "formats/mesh.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "base/errors.h"

namespace hair {
namespace {

TriangleMesh UnitCube() {
  TriangleMesh mesh;
  mesh.vertices = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  mesh.faces = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
  return mesh;
}

class MeshFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("hair_mesh_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST(Mesh, CubeAreaIsSix) { EXPECT_DOUBLE_EQ(SurfaceArea(UnitCube()), 6.0); }

TEST(Mesh, BoundsOfACubeAndOfNothing) {
  EXPECT_EQ(MeshBounds(UnitCube()), (std::array<float, 6>{0, 0, 0, 1, 1, 1}));
  EXPECT_EQ(MeshBounds(TriangleMesh()), (std::array<float, 6>{}));
}

TEST_F(MeshFiles, ObjPlyAndOffRoundTripThroughOpenMesh) {
  const TriangleMesh cube = UnitCube();
  for (const char* name : {"cube.obj", "cube.ply", "cube.off"}) {
    WriteTriangleMesh(cube, dir_ / name);
    const TriangleMesh back = ReadTriangleMesh(dir_ / name);
    EXPECT_EQ(back.num_vertices(), 8u) << name;
    EXPECT_EQ(back.num_faces(), 12u) << name;
    EXPECT_NEAR(SurfaceArea(back), 6.0, 1e-6) << name;
  }
  // Only the three files: the temporaries were renamed away.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir_), std::filesystem::directory_iterator()), 3);
}

TEST_F(MeshFiles, BadInputIsReportedWithItsPath) {
  EXPECT_THROW(ReadTriangleMesh(dir_ / "absent.obj"), IoError);
  EXPECT_THROW(ReadTriangleMesh(dir_ / "mesh.stl"), ValueError);
  {
    std::ofstream out(dir_ / "garbage.off");
    out << "OFF\n3 1 0\n0 0 0\n";
  }
  try {
    ReadTriangleMesh(dir_ / "garbage.off");
    FAIL() << "expected a FormatError";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("garbage.off"), std::string::npos);
  }
}

TEST(Mesh, ValidateRejectsOutOfRangeFaces) {
  TriangleMesh mesh = UnitCube();
  mesh.faces[5] = 99;
  EXPECT_THROW(mesh.Validate("m"), ValueError);
}

}  // namespace
}  // namespace hair

# Every dependency comes from Debian 12's packages (scripts/install-deps.sh); the CMake names are
# those measured in ../shared/DEPENDENCIES.md. Layers find only what they use, so that the
# formats-only sanitizer and fuzz builds stay light.
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(OpenMesh REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio dnn)  # formats writes the runs' PNGs.
if(HAIR_BUILD_TESTS)
  find_package(GTest REQUIRED CONFIG)
  include(GoogleTest)
endif()
if(NOT HAIR_FORMATS_ONLY)
  find_package(CLI11 REQUIRED CONFIG)
  find_package(TBB REQUIRED)  # Before OpenVDB: its module folder has a FindTBB of its own.
  list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
  find_package(OpenVDB REQUIRED)
  find_package(dlib REQUIRED CONFIG)
  find_package(Eigen3 3.4 REQUIRED CONFIG)
  find_package(embree 3 REQUIRED CONFIG)
  find_package(SQLite3 REQUIRED)  # COLMAP's database, read for reproducible matching.
  find_package(flann REQUIRED CONFIG)
  find_package(CGAL REQUIRED CONFIG)  # Header-only: the deformation's closest-point and k-nearest queries.
  find_package(Ceres REQUIRED CONFIG)  # Ceres::ceres: the head fit (recon/c_face).
  # FLANN's serialisation (flann/util/serialization.h) calls LZ4, but flann::flann_cpp does not link it.
  find_library(HAIR_LZ4_LIBRARY lz4 REQUIRED)
  set(HDF5_PREFER_PARALLEL OFF)  # libflann-dev pulls in parallel HDF5: CMake's module picks the serial one.
  find_package(HDF5 REQUIRED COMPONENTS C CXX)
  if(HAIR_BUILD_BENCHMARKS)
    find_package(benchmark REQUIRED CONFIG)
  endif()
endif()

# Tests that use the third-party data in ../shared/data find it here; they skip when it is absent.
set(HAIR_SHARED_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH "Third-party test data (../shared/data)")

# All dependencies come from Debian 12 packages (see scripts/install_deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d video)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# PCL only for the registration baselines in mapping/ (no io: that pulls in VTK).
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search registration)
find_package(opengv REQUIRED)
find_package(Threads REQUIRED)
if(PERCH_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PERCH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# SuiteSparse is used through Ceres; check that Ceres was built with it, since the batch
# smoother relies on SPARSE_NORMAL_CHOLESKY.
if(NOT Ceres_FOUND OR NOT CERES_VERSION VERSION_GREATER_EQUAL 2.1)
  message(FATAL_ERROR "perch needs Ceres >= 2.1")
endif()

# An interface target for PCL, linked PRIVATE by mapping/ so that PCL's include paths and
# definitions never reach the targets that use mapping.
add_library(perch_pcl INTERFACE)
target_include_directories(perch_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
target_link_libraries(perch_pcl INTERFACE ${PCL_LIBRARIES})
target_compile_definitions(perch_pcl INTERFACE ${PCL_DEFINITIONS})

perch_add_module(core DEPS Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d yaml-cpp)

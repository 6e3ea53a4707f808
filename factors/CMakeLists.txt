perch_add_module(factors DEPS perch::core Ceres::ceres)

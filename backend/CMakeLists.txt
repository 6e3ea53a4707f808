perch_add_module(backend DEPS perch::core perch::factors Ceres::ceres)

perch_add_module(mapping DEPS perch::core ${OpenCV_LIBS} perch_pcl)

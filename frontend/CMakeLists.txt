perch_add_module(frontend DEPS perch::core perch::mapping ${OpenCV_LIBS} opengv)

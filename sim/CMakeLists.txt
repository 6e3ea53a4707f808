perch_add_module(sim DEPS perch::core ${OpenCV_LIBS})

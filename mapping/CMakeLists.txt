perch_add_module(mapping DEPS perch::core ${OpenCV_LIBS} glog::glog)
# PCL stays private: only mapping's .cc files include it (the registration baselines).
target_link_libraries(perch_mapping PRIVATE perch_pcl)
# GCC 12 reports -Warray-bounds inside Eigen's SSE loads where PCL's registration templates
# instantiate them (false positives in third-party code); keep them out of -Werror builds.
set_source_files_properties(pcl_registration.cc PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
